//! Blob filters (§3.1) and the target finder: threshold → label → filter →
//! pick.

use image::GrayImage;

use crate::blob::Blob;
use crate::error::VisionError;
use crate::label::brushfire;
use crate::threshold::{Polarity, histogram, otsu_from_histogram};

/// How the threshold level is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ThresholdLevel {
    /// A fixed level (Eq. 6).
    Fixed(u8),
    /// Otsu's level of each frame ([`otsu_level`](crate::otsu_level)).
    #[default]
    Otsu,
}

impl ThresholdLevel {
    /// The level for `image`.
    pub fn level_for(self, image: &GrayImage) -> u8 {
        match self {
            ThresholdLevel::Fixed(t) => t,
            ThresholdLevel::Otsu => crate::otsu_level(image),
        }
    }
}

/// An axis-aligned image region, inclusive, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Region {
    /// Leftmost column.
    pub left: f64,
    /// Topmost row.
    pub top: f64,
    /// Rightmost column.
    pub right: f64,
    /// Bottommost row.
    pub bottom: f64,
}

impl Region {
    /// Checks that every side is finite and the sides are ordered; the
    /// error names the parameter as `name`.
    pub(crate) fn validate(&self, name: &'static str) -> Result<(), VisionError> {
        let finite = [self.left, self.top, self.right, self.bottom]
            .iter()
            .all(|v| v.is_finite());
        if !finite || self.left > self.right || self.top > self.bottom {
            return Err(VisionError::InvalidParameter {
                name,
                reason: format!("not a finite, ordered region: {self:?}"),
            });
        }
        Ok(())
    }

    /// True if `(x, y)` lies inside.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.left && x <= self.right && y >= self.top && y <= self.bottom
    }
}

/// The three filters of §3.1.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct BlobFilter {
    /// Size filter: smallest accepted area, px (thesis: 100).
    pub min_area: u64,
    /// Size filter: largest accepted area, px (thesis: 20000).
    pub max_area: u64,
    /// Shape filter: largest accepted [`Blob::perimeter_ratio`] (boundary
    /// pixels per pixel). Ragged specular artefacts are nearly all boundary;
    /// a solid 10×10 square has 0.36, a 3-px-wide bar about 0.7.
    pub max_perimeter_ratio: f64,
    /// Position filter: when set, the centroid must lie inside this region.
    pub window: Option<Region>,
}

impl Default for BlobFilter {
    fn default() -> Self {
        Self {
            min_area: 100,
            max_area: 20_000,
            max_perimeter_ratio: 0.8,
            window: None,
        }
    }
}

impl BlobFilter {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), VisionError> {
        if self.min_area > self.max_area {
            return Err(VisionError::InvalidParameter {
                name: "min_area",
                reason: format!("{} exceeds max_area {}", self.min_area, self.max_area),
            });
        }
        if self.max_perimeter_ratio.is_nan() || self.max_perimeter_ratio <= 0.0 {
            return Err(VisionError::InvalidParameter {
                name: "max_perimeter_ratio",
                reason: format!("must be positive, got {}", self.max_perimeter_ratio),
            });
        }
        if let Some(w) = self.window {
            w.validate("window")?;
        }
        Ok(())
    }

    /// True if the blob passes all three filters.
    pub fn accepts(&self, blob: &Blob) -> bool {
        (self.min_area..=self.max_area).contains(&blob.area)
            && blob.perimeter_ratio() <= self.max_perimeter_ratio
            && self
                .window
                .is_none_or(|w| w.contains(blob.centroid.0, blob.centroid.1))
    }

    /// The blobs that pass, in their original order.
    pub fn apply<'a>(&self, blobs: &'a [Blob]) -> Vec<&'a Blob> {
        blobs.iter().filter(|b| self.accepts(b)).collect()
    }
}

/// Which of several candidates becomes the target.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Pick {
    /// The largest area (ties: the first in raster order).
    #[default]
    Largest,
    /// The centroid nearest to this point (x, y) (ties: the first).
    NearestTo(f64, f64),
}

/// Everything [`find_target`] needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct TargetConfig {
    /// Bright part on dark table, or dark on bright.
    pub polarity: Polarity,
    /// Fixed or automatic threshold level.
    pub level: ThresholdLevel,
    /// Size, shape and position filters.
    pub filter: BlobFilter,
    /// How to choose among candidates.
    pub pick: Pick,
    /// Fail with [`VisionError::TooManyTargets`] unless exactly one blob
    /// passes the filter (the thesis' one-part-in-view assumption).
    pub require_single: bool,
    /// Fail with [`VisionError::TouchesBorder`] when the chosen target touches
    /// the image border (it may be clipped).
    pub reject_border: bool,
}

impl TargetConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), VisionError> {
        self.filter.validate()?;
        if let Pick::NearestTo(x, y) = self.pick
            && !(x.is_finite() && y.is_finite())
        {
            return Err(VisionError::InvalidParameter {
                name: "pick",
                reason: format!("NearestTo({x}, {y}) is not finite"),
            });
        }
        Ok(())
    }
}

/// The chosen part and how it was found.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Target {
    /// Its blob features.
    pub blob: Blob,
    /// The threshold level used.
    pub level: u8,
    /// The polarity used.
    pub polarity: Polarity,
    /// How many blobs passed the filter.
    pub candidates: usize,
    /// How many blobs the thresholded image had.
    pub blobs: usize,
}

impl Target {
    /// The target's own mask (255 on its pixels, 0 elsewhere) in `image`, the
    /// frame it was found in: re-thresholds and burns from the blob's seed.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] if the seed is not a part pixel of
    /// `image` (a different frame).
    pub fn mask(&self, image: &GrayImage) -> Result<GrayImage, VisionError> {
        let (w, h) = image.dimensions();
        let (sx, sy) = self.blob.seed;
        if sx >= w
            || sy >= h
            || !self
                .polarity
                .is_part(image.get_pixel(sx, sy)[0], self.level)
        {
            return Err(VisionError::InvalidParameter {
                name: "image",
                reason: format!("the target's seed ({sx}, {sy}) is not a part pixel of this image"),
            });
        }
        let mut state = part_states(image, self.polarity, self.level);
        let raw = crate::label::burn_one(&mut state, w, h, (sx, sy));
        GrayImage::from_raw(w, h, raw).ok_or(VisionError::EmptyImage {
            width: w,
            height: h,
        })
    }
}

/// 0/1 part states of a frame.
pub(crate) fn part_states(image: &GrayImage, polarity: Polarity, level: u8) -> Vec<u8> {
    match polarity {
        Polarity::BrightOnDark => image
            .as_raw()
            .iter()
            .map(|&g| u8::from(g > level))
            .collect(),
        Polarity::DarkOnBright => image
            .as_raw()
            .iter()
            .map(|&g| u8::from(g <= level))
            .collect(),
    }
}

/// Finds the target (§3.1): threshold at the configured level and polarity,
/// label 8-connected blobs, apply the size/shape/position filters and pick
/// one.
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::InvalidParameter`] (bad
/// config), [`VisionError::NoTarget`], [`VisionError::TooManyTargets`] (with
/// `require_single`), [`VisionError::TouchesBorder`] (with `reject_border`).
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_vision::{TargetConfig, find_target};
/// let frame = GrayImage::from_fn(640, 480, |x, y| {
///     let (dx, dy) = (x as f64 - 300.0, y as f64 - 200.0);
///     Luma([if dx * dx + dy * dy <= 40.0 * 40.0 { 220 } else { 30 }])
/// });
/// let target = find_target(&frame, &TargetConfig::default()).unwrap();
/// assert!((target.blob.centroid.0 - 300.0).abs() < 0.05);
/// assert!(target.blob.compactness() < 1.08);
/// ```
pub fn find_target(image: &GrayImage, config: &TargetConfig) -> Result<Target, VisionError> {
    config.validate()?;
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    let level = match config.level {
        ThresholdLevel::Fixed(t) => t,
        ThresholdLevel::Otsu => otsu_from_histogram(&histogram(image)),
    };
    let mut state = part_states(image, config.polarity, level);
    let blobs = brushfire(&mut state, w, h, None);
    let candidates = config.filter.apply(&blobs);
    if candidates.is_empty() {
        return Err(VisionError::NoTarget { blobs: blobs.len() });
    }
    if config.require_single && candidates.len() > 1 {
        return Err(VisionError::TooManyTargets {
            count: candidates.len(),
        });
    }
    let chosen = match config.pick {
        Pick::Largest => candidates
            .iter()
            .copied()
            .reduce(|best, b| if b.area > best.area { b } else { best }),
        Pick::NearestTo(px, py) => {
            let d = |b: &Blob| (b.centroid.0 - px).hypot(b.centroid.1 - py);
            candidates
                .iter()
                .copied()
                .reduce(|best, b| if d(b) < d(best) { b } else { best })
        }
    }
    .ok_or(VisionError::NoTarget { blobs: blobs.len() })?;
    if config.reject_border && chosen.touches_border {
        return Err(VisionError::TouchesBorder { bbox: chosen.bbox });
    }
    Ok(Target {
        blob: chosen.clone(),
        level,
        polarity: config.polarity,
        candidates: candidates.len(),
        blobs: blobs.len(),
    })
}
