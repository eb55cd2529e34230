//! Thresholding (§3.1, Eqs. 6–7), Otsu's automatic level and polarity.

use image::GrayImage;

/// Which side of the threshold the part is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Polarity {
    /// A bright part on a dark background: part pixels are `> level`.
    #[default]
    BrightOnDark,
    /// A dark part on a bright background: part pixels are `≤ level`.
    DarkOnBright,
}

impl Polarity {
    /// True if gray value `g` is part under threshold `level`.
    #[inline]
    pub fn is_part(self, g: u8, level: u8) -> bool {
        match self {
            Polarity::BrightOnDark => g > level,
            Polarity::DarkOnBright => g <= level,
        }
    }

    /// The other polarity.
    pub fn opposite(self) -> Polarity {
        match self {
            Polarity::BrightOnDark => Polarity::DarkOnBright,
            Polarity::DarkOnBright => Polarity::BrightOnDark,
        }
    }

    /// The binary mask (255 part, 0 background) of `image` at `level`.
    pub fn binarize(self, image: &GrayImage, level: u8) -> GrayImage {
        map(image, |g| self.is_part(g, level))
    }
}

fn map(image: &GrayImage, part: impl Fn(u8) -> bool) -> GrayImage {
    let raw = image
        .as_raw()
        .iter()
        .map(|&g| if part(g) { 255 } else { 0 })
        .collect();
    GrayImage::from_raw(image.width(), image.height(), raw)
        .unwrap_or_else(|| GrayImage::new(image.width(), image.height()))
}

/// Eq. 6: 255 where the pixel is brighter than `t`, 0 elsewhere (the printed
/// equation leaves `= t` open; it goes to 0 here).
///
/// ```
/// use image::{GrayImage, Luma};
/// let img = GrayImage::from_fn(3, 1, |x, _| Luma([[10, 100, 200][x as usize]]));
/// let bin = vgr_vision::threshold(&img, 100);
/// assert_eq!(bin.as_raw(), &vec![0, 0, 255]);
/// ```
pub fn threshold(image: &GrayImage, t: u8) -> GrayImage {
    map(image, |g| g > t)
}

/// Eq. 7: 255 where the pixel's gray level is in the allowed set `allowed`
/// (indexed by gray level), 0 elsewhere.
pub fn threshold_set(image: &GrayImage, allowed: &[bool; 256]) -> GrayImage {
    map(image, |g| allowed[usize::from(g)])
}

/// Otsu's level: the `t` that maximises the between-class variance of the
/// split `≤ t` / `> t` of the gray histogram, so that `threshold(image, t)`
/// separates the two modes. Ties go to the lowest `t`; an empty image gives 0
/// and a single-level image that level.
///
/// ```
/// use image::{GrayImage, Luma};
/// let img = GrayImage::from_fn(10, 10, |x, _| Luma([if x < 4 { 30 } else { 200 }]));
/// let t = vgr_vision::otsu_level(&img);
/// assert!((30..200).contains(&t));
/// ```
pub fn otsu_level(image: &GrayImage) -> u8 {
    otsu_from_histogram(&histogram(image))
}

/// Gray-level histogram. Eight interleaved partial histograms break the
/// store-to-load dependency when neighbouring pixels share a level (a frame
/// is mostly one background level).
pub(crate) fn histogram(image: &GrayImage) -> [u64; 256] {
    let mut total = [0u64; 256];
    // u32 partial counters: a block of at most 2³² − 1 pixels cannot overflow.
    for block in image.as_raw().chunks(u32::MAX as usize) {
        let mut parts = [[0u32; 256]; 8];
        let mut octets = block.chunks_exact(8);
        for o in &mut octets {
            for (part, &g) in parts.iter_mut().zip(o) {
                part[usize::from(g)] += 1;
            }
        }
        for &g in octets.remainder() {
            parts[0][usize::from(g)] += 1;
        }
        for (g, t) in total.iter_mut().enumerate() {
            *t += parts.iter().map(|p| u64::from(p[g])).sum::<u64>();
        }
    }
    total
}

pub(crate) fn otsu_from_histogram(hist: &[u64; 256]) -> u8 {
    let total: u64 = hist.iter().sum();
    if total == 0 {
        return 0;
    }
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(g, &n)| g as f64 * n as f64)
        .sum();
    let (mut weight_low, mut sum_low) = (0u64, 0f64);
    let (mut best, mut best_t) = (-1f64, None);
    for (t, &n) in hist.iter().enumerate() {
        weight_low += n;
        sum_low += t as f64 * n as f64;
        let weight_high = total - weight_low;
        if weight_low == 0 || weight_high == 0 {
            continue;
        }
        let mean_low = sum_low / weight_low as f64;
        let mean_high = (sum_all - sum_low) / weight_high as f64;
        let between = weight_low as f64 * weight_high as f64 * (mean_low - mean_high).powi(2);
        if between > best {
            best = between;
            best_t = Some(t);
        }
    }
    match best_t {
        Some(t) => t as u8,
        // One gray level only: nothing to split.
        None => hist.iter().position(|&n| n > 0).unwrap_or(0) as u8,
    }
}
