//! Binary opening and closing with a square structuring element, by box
//! counts on a summed-area table: O(1) per pixel whatever the radius.
//!
//! (imageproc 0.27's `open`/`close` take a distance norm and cost time that
//! grows with the radius; a square of half-side `r` is the L∞ ball, which the
//! box count gives exactly.)

use image::GrayImage;

use super::integral::Integral;

/// Dilation (`grow`) or erosion (`!grow`) of the nonzero pixels by the
/// square of half-side `radius`. Off the image counts as background for a
/// dilation and as foreground for an erosion (so a part clipped by the frame
/// is not eaten from the edge).
fn morph(mask: &GrayImage, radius: u32, grow: bool) -> GrayImage {
    let (w, h) = mask.dimensions();
    if radius == 0 || w == 0 || h == 0 {
        return mask.clone();
    }
    let raw = mask.as_raw();
    let sums = Integral::new(w, h, |i| u32::from(raw[i] != 0));
    GrayImage::from_fn(w, h, |x, y| {
        let (on, inside) = sums.box_around(x, y, radius);
        let keep = if grow { on > 0 } else { on == inside };
        image::Luma([if keep { 255 } else { 0 }])
    })
}

/// Opening (erode, then dilate) by a square of half-side `radius` px:
/// removes specks and strands thinner than `2·radius + 1` px, keeps the rest
/// of each shape. `radius` 0 returns the mask unchanged.
///
/// ```
/// use image::{GrayImage, Luma};
/// let mut mask = GrayImage::new(40, 40);
/// for y in 10..30 { for x in 10..30 { mask.put_pixel(x, y, Luma([255])); } }
/// mask.put_pixel(2, 2, Luma([255])); // a speck
/// let opened = vgr_vision::open(&mask, 1);
/// assert_eq!(opened.get_pixel(2, 2)[0], 0);
/// assert_eq!(opened.pixels().filter(|p| p[0] != 0).count(), 400);
/// ```
pub fn open(mask: &GrayImage, radius: u32) -> GrayImage {
    morph(&morph(mask, radius, false), radius, true)
}

/// Closing (dilate, then erode) by a square of half-side `radius` px: fills
/// gaps and notches narrower than `2·radius + 1` px. `radius` 0 returns the
/// mask unchanged.
pub fn close(mask: &GrayImage, radius: u32) -> GrayImage {
    morph(&morph(mask, radius, true), radius, false)
}
