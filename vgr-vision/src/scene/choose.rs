//! Choosing the part among the foreground's blobs.

use crate::blob::Blob;
use crate::target::Region;

/// Why a blob of the foreground was not taken as the part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SkipReason {
    /// Smaller than [`PartChoice::min_area_fraction`] of the image.
    TooSmall,
    /// Larger than [`PartChoice::max_area_fraction`] of the image.
    TooLarge,
    /// Touches the image border (it may be clipped, or be the floor around
    /// the table) and [`PartChoice::allow_border`] is off.
    TouchesBorder,
    /// Its centroid lies outside [`PartChoice::region`].
    OutsideRegion,
}

/// How qualifying blobs are ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Ranking {
    /// Nearest the focus point (the region's centre, else the image centre)
    /// first, measured to the blob's bounding box — zero when the box holds
    /// the point, so a large part over the centre beats a speck near it —
    /// then the larger: a cell that looks down at where parts are presented.
    #[default]
    NearestFocus,
    /// The largest first: one part on a plain background, wherever it lies.
    Largest,
}

/// How the part is chosen among the blobs of the cleaned foreground.
///
/// Rule: a blob qualifies when its area is within the area window, it does
/// not touch the border (unless allowed) and its centroid lies in the region
/// (when one is given). Qualifying blobs are ordered by [`Ranking`]; ties
/// keep raster order.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct PartChoice {
    /// Smallest part, as a fraction of the image's pixels (default 0.001:
    /// 307 px at 640 × 480).
    pub min_area_fraction: f64,
    /// Largest part, as a fraction of the image's pixels (default 0.25).
    pub max_area_fraction: f64,
    /// Accept blobs that touch the image border (default false).
    pub allow_border: bool,
    /// Where the part is expected; `None` is the whole image.
    pub region: Option<Region>,
    /// How qualifying blobs are ordered (default nearest the focus).
    pub rank: Ranking,
}

impl Default for PartChoice {
    fn default() -> Self {
        Self {
            min_area_fraction: 0.001,
            max_area_fraction: 0.25,
            allow_border: false,
            region: None,
            rank: Ranking::NearestFocus,
        }
    }
}

impl PartChoice {
    /// Why `blob` does not qualify in a `w × h` image, if it does not.
    pub(crate) fn skip_reason(&self, blob: &Blob, w: u32, h: u32) -> Option<SkipReason> {
        let pixels = f64::from(w) * f64::from(h);
        let area = blob.area as f64;
        if area < self.min_area_fraction * pixels {
            Some(SkipReason::TooSmall)
        } else if area > self.max_area_fraction * pixels {
            Some(SkipReason::TooLarge)
        } else if blob.touches_border && !self.allow_border {
            Some(SkipReason::TouchesBorder)
        } else if self
            .region
            .is_some_and(|r| !r.contains(blob.centroid.0, blob.centroid.1))
        {
            Some(SkipReason::OutsideRegion)
        } else {
            None
        }
    }

    /// The focus point of the ranking.
    pub(crate) fn focus(&self, w: u32, h: u32) -> (f64, f64) {
        match self.region {
            Some(r) => ((r.left + r.right) / 2.0, (r.top + r.bottom) / 2.0),
            None => ((f64::from(w) - 1.0) / 2.0, (f64::from(h) - 1.0) / 2.0),
        }
    }
}

/// Distance from `p` to the blob's bounding box (0 inside).
pub(crate) fn distance_to_box(blob: &Blob, (px, py): (f64, f64)) -> f64 {
    let b = blob.bbox;
    let dx = (f64::from(b.left) - px)
        .max(px - f64::from(b.right))
        .max(0.0);
    let dy = (f64::from(b.top) - py)
        .max(py - f64::from(b.bottom))
        .max(0.0);
    dx.hypot(dy)
}
