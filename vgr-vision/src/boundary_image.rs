//! The boundary image of §3.3 (Fig. 4): background 0, interior 255, and every
//! boundary pixel carrying the orientation of the surface normal.

use image::GrayImage;

/// Gray level of background pixels in a [`BoundaryImage`].
pub const BACKGROUND: u8 = 0;
/// Gray level of interior pixels in a [`BoundaryImage`].
pub const INTERIOR: u8 = 255;

/// Encodes an orientation (rad, any value; taken modulo π) as a boundary gray
/// level in `1..=254`.
pub fn encode_orientation(angle: f32) -> u8 {
    let pi = std::f32::consts::PI;
    let folded = angle.rem_euclid(pi);
    if !folded.is_finite() {
        return 1;
    }
    let bin = (folded / pi * 254.0).floor() as i32;
    (bin.clamp(0, 253) + 1) as u8
}

/// Decodes a boundary gray level (`1..=254`) to the centre of its orientation
/// bin in `[0, π)`; `None` for background (0) and interior (255).
pub fn decode_orientation(level: u8) -> Option<f32> {
    match level {
        BACKGROUND | INTERIOR => None,
        g => Some((f32::from(g - 1) + 0.5) / 254.0 * std::f32::consts::PI),
    }
}

/// A part's silhouette with its boundary coded by normal orientation.
///
/// Built by [`boundary_image`](crate::boundary_image()) from a mask; the
/// planner in `vgr-grasp` reads it. Orientations are in pixel coordinates
/// (x right, y down): the normal at a boundary pixel is ±(cos θ, sin θ).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryImage {
    image: GrayImage,
}

impl BoundaryImage {
    /// Wraps an already encoded image: 0 background, 255 interior, 1..=254 a
    /// boundary pixel with its orientation (see [`encode_orientation`]).
    pub fn from_encoded(image: GrayImage) -> Self {
        Self { image }
    }

    /// Width, px.
    pub fn width(&self) -> u32 {
        self.image.width()
    }

    /// Height, px.
    pub fn height(&self) -> u32 {
        self.image.height()
    }

    fn level(&self, x: u32, y: u32) -> Option<u8> {
        (x < self.image.width() && y < self.image.height()).then(|| self.image.get_pixel(x, y)[0])
    }

    /// The normal orientation in `[0, π)` at a boundary pixel; `None` off the
    /// boundary or outside the image.
    pub fn normal_at(&self, x: u32, y: u32) -> Option<f32> {
        self.level(x, y).and_then(decode_orientation)
    }

    /// True for a boundary pixel.
    pub fn is_boundary(&self, x: u32, y: u32) -> bool {
        self.normal_at(x, y).is_some()
    }

    /// True for an interior (part, not boundary) pixel.
    pub fn is_interior(&self, x: u32, y: u32) -> bool {
        self.level(x, y) == Some(INTERIOR)
    }

    /// True for background; pixels outside the image count as background.
    pub fn is_background(&self, x: u32, y: u32) -> bool {
        self.level(x, y).is_none_or(|g| g == BACKGROUND)
    }

    /// True for any part pixel: boundary or interior.
    pub fn is_part(&self, x: u32, y: u32) -> bool {
        !self.is_background(x, y)
    }

    /// The encoded image (borrowed).
    pub fn as_image(&self) -> &GrayImage {
        &self.image
    }

    /// How many boundary pixels the image holds (what a planner that
    /// evaluates every one, such as `vgr_grasp::plan_exhaustive`, costs).
    ///
    /// ```
    /// use image::{GrayImage, Luma};
    /// use vgr_vision::{ShellParams, boundary_image};
    /// let mask = GrayImage::from_fn(20, 20, |x, y| {
    ///     Luma([if (5..15).contains(&x) && (5..15).contains(&y) { 255 } else { 0 }])
    /// });
    /// // A 10 × 10 square's ring of edge pixels.
    /// assert_eq!(boundary_image(&mask, &ShellParams::default())?.boundary_pixel_count(), 36);
    /// # Ok::<(), vgr_vision::VisionError>(())
    /// ```
    pub fn boundary_pixel_count(&self) -> usize {
        self.image
            .as_raw()
            .iter()
            .filter(|&&g| g != BACKGROUND && g != INTERIOR)
            .count()
    }

    /// The encoded image.
    pub fn into_image(self) -> GrayImage {
        self.image
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_round_trips_within_half_a_bin() {
        let half_bin = std::f32::consts::PI / 254.0 / 2.0 + 1e-6;
        for i in 0..1000 {
            let angle = i as f32 / 1000.0 * std::f32::consts::PI;
            let decoded = decode_orientation(encode_orientation(angle)).expect("boundary level");
            assert!((decoded - angle).abs() <= half_bin, "{angle} -> {decoded}");
        }
        assert_eq!(
            encode_orientation(std::f32::consts::PI),
            encode_orientation(0.0)
        );
        assert_eq!(encode_orientation(f32::NAN), 1);
    }
}
