//! Background models on gray levels: a global level, a local (adaptive)
//! level, the difference from a reference photo.

use image::GrayImage;

use super::input::border_pixels;
use super::integral::Integral;
use crate::threshold::Polarity;

/// The polarity under which most of the image border is background at
/// `level`: a photo's frame edge is mostly table.
pub(crate) fn border_polarity(gray: &GrayImage, level: u8) -> Polarity {
    let (w, h) = gray.dimensions();
    let (mut bright, mut total) = (0usize, 0usize);
    for (x, y) in border_pixels(w, h) {
        total += 1;
        bright += usize::from(gray.get_pixel(x, y)[0] > level);
    }
    if 2 * bright > total {
        Polarity::DarkOnBright
    } else {
        Polarity::BrightOnDark
    }
}

/// How the local level of [`Background::Adaptive`](super::Background::Adaptive)
/// is computed from the window around each pixel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum AdaptiveMethod {
    /// The window's mean gray (an integral-image mean, as OpenCV's
    /// `ADAPTIVE_THRESH_MEAN_C`); a part pixel differs from it by more than
    /// the offset.
    #[default]
    Mean,
    /// Sauvola's level `m·(1 + k·(s/128 − 1))` from the window's mean `m` and
    /// standard deviation `s`, on the image turned so that parts are dark;
    /// `k` is typically 0.2–0.5. Suits print and texture better than the
    /// mean; the offset is added to the difference as for `Mean`.
    Sauvola {
        /// Sensitivity `k`.
        k: f64,
    },
}

/// Adaptive foreground: 1 where the pixel is more "part-like" than its
/// window's level by `offset`.
pub(crate) fn adaptive(
    gray: &GrayImage,
    polarity: Polarity,
    method: AdaptiveMethod,
    radius: u32,
    offset: f64,
) -> Vec<u8> {
    let (w, h) = gray.dimensions();
    let raw = gray.as_raw();
    // Work on "darkness" for DarkOnBright so both polarities read "part is
    // above the level".
    let value = |i: usize| match polarity {
        Polarity::BrightOnDark => raw[i],
        Polarity::DarkOnBright => 255 - raw[i],
    };
    let sums = Integral::new(w, h, |i| u64::from(value(i)));
    let squares = match method {
        AdaptiveMethod::Mean => None,
        AdaptiveMethod::Sauvola { .. } => Some(Integral::new(w, h, |i| {
            let v = u64::from(value(i));
            v * v
        })),
    };
    let mut out = vec![0u8; raw.len()];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let (sum, n) = sums.box_around(x, y, radius);
            let mean = sum as f64 / f64::from(n);
            let level = match (method, &squares) {
                (AdaptiveMethod::Sauvola { k }, Some(sq)) => {
                    let (s2, _) = sq.box_around(x, y, radius);
                    let var = (s2 as f64 / f64::from(n) - mean * mean).max(0.0);
                    // Sauvola on the inverted image: parts are bright here, so
                    // the level is mirrored: 255 − m'·(1 + k(s/128 − 1)),
                    // with m' = 255 − m the mean of the un-inverted image.
                    255.0 - (255.0 - mean) * (1.0 + k * (var.sqrt() / 128.0 - 1.0))
                }
                _ => mean,
            };
            out[i] = u8::from(f64::from(value(i)) > level + offset);
        }
    }
    out
}

/// 1 where `photo` and `reference` differ by more than `min_difference`
/// gray levels.
pub(crate) fn difference(photo: &[u8], reference: &[u8], min_difference: u8) -> Vec<u8> {
    photo
        .iter()
        .zip(reference)
        .map(|(&a, &b)| u8::from(a.abs_diff(b) > min_difference))
        .collect()
}
