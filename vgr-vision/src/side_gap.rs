//! The external (side) camera measurement `w` (§2, item 11 of §3.2): the
//! vertical pixel distance between the end effector's lowest point and the
//! part's top.
//!
//! Convention agreed with the simulator: the side camera looks along world x,
//! image rows grow downward, the gripper enters the image from the top border
//! and the part stands below it.

use image::GrayImage;

use crate::blob::Blob;
use crate::error::VisionError;
use crate::label::brushfire;
use crate::target::{ThresholdLevel, part_states};
use crate::threshold::Polarity;

/// Parameters of [`measure_side_gap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SideGapConfig {
    /// Polarity of gripper and part against the background (default: bright
    /// objects on a dark background).
    pub polarity: Polarity,
    /// Threshold level.
    pub level: ThresholdLevel,
    /// Blobs smaller than this (px) are noise and ignored.
    pub min_area: u64,
    /// The image row of the table surface, if known. When no separate part is
    /// found and the gripper blob reaches this row, gripper and part have
    /// merged ([`VisionError::Merged`]) rather than the part being missing.
    pub table_row: Option<u32>,
}

impl Default for SideGapConfig {
    fn default() -> Self {
        Self {
            polarity: Polarity::BrightOnDark,
            level: ThresholdLevel::Otsu,
            min_area: 20,
            table_row: None,
        }
    }
}

/// The side camera's view of gripper and part.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SideGap {
    /// `part.bbox.top − gripper.bbox.bottom`, px (rows; ≥ 1 since the part
    /// lies strictly below the gripper).
    pub w: f64,
    /// The end effector's blob.
    pub gripper: Blob,
    /// The part's blob.
    pub part: Blob,
}

/// Measures `w` in a side camera image.
///
/// The gripper is the largest blob touching the top border (or, if none
/// does, the topmost blob); the part is, of the other blobs whose top lies
/// below the gripper's bottom, the largest of those under the gripper (their
/// columns overlap the gripper's), or the largest of all when none is under
/// it; `w = part.top − gripper.bottom` in pixel rows. (With several parts in
/// view, as on a tray, the part under the gripper is the one it is going
/// to; with one part the rule is the largest blob, as before.)
/// Blobs under [`SideGapConfig::min_area`] are ignored.
///
/// # Errors
/// [`VisionError::EmptyImage`]; [`VisionError::NoGripper`] when there is no
/// blob; [`VisionError::Merged`] when there is no part below the gripper and
/// the gripper blob reaches [`SideGapConfig::table_row`];
/// [`VisionError::NoPart`] otherwise when there is no part below.
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_vision::{SideGapConfig, measure_side_gap};
/// let img = GrayImage::from_fn(80, 60, |x, y| {
///     let gripper = (30..50).contains(&x) && y <= 20;
///     let part = (25..55).contains(&x) && (32..50).contains(&y);
///     Luma([if gripper || part { 200 } else { 10 }])
/// });
/// let gap = measure_side_gap(&img, &SideGapConfig::default()).unwrap();
/// assert_eq!(gap.w, 12.0);
/// ```
pub fn measure_side_gap(image: &GrayImage, config: &SideGapConfig) -> Result<SideGap, VisionError> {
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    let level = config.level.level_for(image);
    let mut state = part_states(image, config.polarity, level);
    let blobs: Vec<Blob> = brushfire(&mut state, w, h, None)
        .into_iter()
        .filter(|b| b.area >= config.min_area)
        .collect();
    let at_top = blobs
        .iter()
        .filter(|b| b.bbox.top == 0)
        .reduce(|best, b| if b.area > best.area { b } else { best });
    let gripper = at_top
        .or_else(|| {
            blobs.iter().reduce(|best, b| {
                let higher = (b.bbox.top, std::cmp::Reverse(b.area))
                    < (best.bbox.top, std::cmp::Reverse(best.area));
                if higher { b } else { best }
            })
        })
        .ok_or(VisionError::NoGripper)?;
    let below = || {
        blobs
            .iter()
            .filter(|b| b.label != gripper.label && b.bbox.top > gripper.bbox.bottom)
    };
    let largest = |best: &'_ Blob, b: &'_ Blob| b.area > best.area;
    let under = |b: &&Blob| b.bbox.left <= gripper.bbox.right && b.bbox.right >= gripper.bbox.left;
    let part = below()
        .filter(under)
        .reduce(|best, b| if largest(best, b) { b } else { best })
        .or_else(|| below().reduce(|best, b| if largest(best, b) { b } else { best }));
    let Some(part) = part else {
        return Err(match config.table_row {
            Some(table_row) if gripper.bbox.bottom >= table_row => VisionError::Merged {
                bottom: gripper.bbox.bottom,
                table_row,
            },
            _ => VisionError::NoPart {
                gripper_bottom: gripper.bbox.bottom,
            },
        });
    };
    Ok(SideGap {
        w: f64::from(part.bbox.top - gripper.bbox.bottom),
        gripper: gripper.clone(),
        part: part.clone(),
    })
}
