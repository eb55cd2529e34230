//! Pixels to targets: thresholding, 8-connected brushfire labelling, blob
//! features, the polygon angle of symmetric parts, hole filling, and the
//! boundary image whose edge pixels carry the surface-normal orientation
//! (thesis §3, Fig. 4).
//!
//! Pure: no files, clocks, threads or printing.

mod boundary_image;
mod error;
mod shell;
mod window;

pub use boundary_image::{
    BACKGROUND, BoundaryImage, INTERIOR, decode_orientation, encode_orientation,
};
pub use error::VisionError;
pub use shell::{
    MAX_NORMAL_RADIUS, MAX_SMOOTHING_ITERATIONS, ShellParams, boundary_image, fill_holes,
};
