//! Colour to gray with named luma weights.

use image::{GrayImage, RgbImage};

/// Which weights turn a colour pixel into gray.
///
/// The two common ones give visibly different gray images, and so different
/// blobs at one threshold level (on the OpenCV `stuff.png` photo, 105 blobs
/// against 78 at one level), so a pipeline tuned with one library should say
/// which it used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LumaWeights {
    /// ITU-R BT.601, `Y = 0.299 R + 0.587 G + 0.114 B`, rounded: what OpenCV's
    /// `cvtColor(…, COLOR_RGB2GRAY)` computes (its fixed point, 14-bit
    /// weights 4899, 9617, 1868), and most machine-vision software.
    #[default]
    Bt601,
    /// ITU-R BT.709 (sRGB), `Y = 0.2126 R + 0.7152 G + 0.0722 B`, rounded:
    /// the weights `image`'s `DynamicImage::to_luma8()` / `into_luma8()` use
    /// (2126, 7152, 722 over 10 000); `image` rounds differently, so a few
    /// levels differ by one (checked on every level of each channel in the
    /// tests).
    Bt709,
}

impl LumaWeights {
    /// The gray value of one pixel.
    pub fn luma(self, [r, g, b]: [u8; 3]) -> u8 {
        let (r, g, b) = (u32::from(r), u32::from(g), u32::from(b));
        let y = match self {
            LumaWeights::Bt601 => (4899 * r + 9617 * g + 1868 * b + (1 << 13)) >> 14,
            LumaWeights::Bt709 => (2126 * r + 7152 * g + 722 * b + 5_000) / 10_000,
        };
        // Both weight sets sum to one, so y ≤ 255.
        y.min(255) as u8
    }
}

/// `image` in gray with the given weights.
///
/// ```
/// use image::{Rgb, RgbImage};
/// use vgr_vision::{LumaWeights, to_gray};
/// let red = RgbImage::from_pixel(2, 2, Rgb([200, 0, 0]));
/// assert_eq!(to_gray(&red, LumaWeights::Bt601).get_pixel(0, 0)[0], 60);
/// // `image` itself uses BT.709:
/// assert_eq!(to_gray(&red, LumaWeights::Bt709).get_pixel(0, 0)[0], 43);
/// ```
pub fn to_gray(image: &RgbImage, weights: LumaWeights) -> GrayImage {
    let raw = image
        .as_raw()
        .chunks_exact(3)
        .map(|p| weights.luma([p[0], p[1], p[2]]))
        .collect();
    GrayImage::from_raw(image.width(), image.height(), raw)
        .unwrap_or_else(|| GrayImage::new(image.width(), image.height()))
}
