//! Pixels to targets: thresholding, 8-connected brushfire labelling, blob
//! features, the polygon angle of symmetric parts, hole filling, and the
//! boundary image whose edge pixels carry the surface-normal orientation
//! (thesis §3, Fig. 4).
//!
//! Pixel coordinates everywhere: x (column) grows to the right, y (row)
//! downward, pixel centres at integer coordinates; angles are measured from
//! +x toward +y.
//!
//! Pure: no files, clocks, threads or printing.

mod blob;
mod boundary_image;
mod error;
mod label;
mod polygon;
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
pub use polygon::{polygon_angle, polygon_angle_from_moments};
pub use shell::{
    MAX_NORMAL_RADIUS, MAX_SMOOTHING_ITERATIONS, ShellParams, boundary_image, fill_holes,
};
pub use side_gap::{SideGap, SideGapConfig, measure_side_gap};
pub use target::{BlobFilter, Pick, Region, Target, TargetConfig, ThresholdLevel, find_target};
pub use threshold::{Polarity, otsu_level, threshold, threshold_set};
