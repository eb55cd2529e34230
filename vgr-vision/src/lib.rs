//! Pixels to targets: thresholding, 8-connected brushfire labelling, blob
//! features, the polygon angle of symmetric parts, hole filling, and the
//! boundary image whose edge pixels carry the surface-normal orientation
//! (thesis §3, Fig. 4).
//!
//! Pixel coordinates everywhere: x (column) grows to the right, y (row)
//! downward, pixel centres at integer coordinates; angles are measured from
//! +x toward +y (clockwise as displayed). `vgr_kinematics::ImageState::theta`
//! is measured counter-clockwise as displayed, the negative of these angles
//! (`ImageState::theta_from_pixel_angle`).
//!
//! Pure: no files, clocks, threads or printing.
//!
//! From a frame to the planner's input:
//!
//! ```
//! use image::{GrayImage, Luma};
//! use vgr_vision::{ShellParams, TargetConfig, boundary_image, find_target};
//!
//! // A bright 60×30 bar on a dark table.
//! let frame = GrayImage::from_fn(320, 240, |x, y| {
//!     Luma([if (100..160).contains(&x) && (90..120).contains(&y) { 200 } else { 20 }])
//! });
//! let target = find_target(&frame, &TargetConfig::default())?;
//! assert_eq!(target.blob.area, 60 * 30);
//! assert_eq!(target.blob.centroid, (129.5, 104.5));
//! let shell = boundary_image(&target.mask(&frame)?, &ShellParams::default())?;
//! assert!(shell.is_interior(130, 105) && shell.is_boundary(100, 105));
//! # Ok::<(), vgr_vision::VisionError>(())
//! ```

mod blob;
mod boundary_image;
mod bytes;
mod error;
mod label;
mod parts;
mod polygon;
mod scene;
mod shell;
mod side_gap;
mod target;
mod threshold;
mod window;

pub use blob::{Blob, BoundingBox, CentralMoments};
pub use boundary_image::{
    BACKGROUND, BoundaryImage, INTERIOR, decode_orientation, encode_orientation,
};
pub use error::VisionError;
pub use label::{Labelling, label_blobs};
pub use parts::{FoundPart, PartsConfig, find_parts};
pub use polygon::{polygon_angle, polygon_angle_from_moments};
pub use scene::{
    AdaptiveMethod, Background, Candidate, CleanUp, ColourModel, DepthImage, DepthModel,
    DepthSurface, LumaWeights, MAX_SCENE_RADIUS, ModelUsed, PartChoice, Photo, Ranking, Scene,
    SceneConfig, ScenePart, SkipReason, TableColour, close, find_part, open, scene_foreground,
    to_gray,
};
pub use shell::{
    MAX_NORMAL_RADIUS, MAX_SMOOTHING_ITERATIONS, ShellParams, boundary_image, fill_holes,
};
pub use side_gap::{SideGap, SideGapConfig, measure_side_gap};
pub use target::{BlobFilter, Pick, Region, Target, TargetConfig, ThresholdLevel, find_target};
pub use threshold::{Polarity, otsu_level, threshold, threshold_set};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
