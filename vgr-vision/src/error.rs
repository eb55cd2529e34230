use thiserror::Error;

use crate::blob::BoundingBox;

/// What went wrong in a vision computation.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum VisionError {
    /// The image has no pixels.
    #[error("image is empty ({width}×{height})")]
    EmptyImage {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// Two images of one scene differ in size.
    #[error("{what} is {found:?} px where the photo is {expected:?}")]
    SizeMismatch {
        /// Which image.
        what: &'static str,
        /// The photo's width and height.
        expected: (u32, u32),
        /// This image's width and height.
        found: (u32, u32),
    },
    /// A depth image without a single valid pixel (all zero, negative or NaN).
    #[error("the depth image has no valid pixel")]
    NoDepth,
    /// No blob of a scene qualified as the part.
    #[error(
        "no part in the scene: of {blobs} blobs, {too_small} too small, {too_large} too large, {on_border} on the border, {outside_region} outside the region"
    )]
    NoScenePart {
        /// Blobs in the cleaned foreground.
        blobs: usize,
        /// Skipped as too small.
        too_small: usize,
        /// Skipped as too large.
        too_large: usize,
        /// Skipped for touching the border.
        on_border: usize,
        /// Skipped for lying outside the region.
        outside_region: usize,
    },
    /// No blob passed the filter.
    #[error("no target: none of the {blobs} blobs passed the filter")]
    NoTarget {
        /// How many blobs the image had before filtering.
        blobs: usize,
    },
    /// Exactly one target was demanded but several passed the filter.
    #[error("{count} blobs passed the filter where exactly one target was demanded")]
    TooManyTargets {
        /// How many passed.
        count: usize,
    },
    /// The target touches the image border, so it may be clipped.
    #[error("target touches the image border (bounding box {bbox:?})")]
    TouchesBorder {
        /// The target's bounding box.
        bbox: BoundingBox,
    },
    /// The shape has no measurable n-fold orientation (e.g. a disc).
    #[error("the blob has no measurable {sides}-fold orientation")]
    NoOrientation {
        /// The symmetry order asked for.
        sides: u32,
    },
    /// The side camera image shows no gripper (no blob at all).
    #[error("side camera: no gripper blob")]
    NoGripper,
    /// The side camera image shows no part below the gripper.
    #[error("side camera: no part below the gripper (bottom row {gripper_bottom})")]
    NoPart {
        /// The gripper blob's lowest row.
        gripper_bottom: u32,
    },
    /// Gripper and part appear as one blob in the side camera image.
    #[error(
        "side camera: gripper and part have merged (blob reaches row {bottom}, table at {table_row})"
    )]
    Merged {
        /// The merged blob's lowest row.
        bottom: u32,
        /// The configured table row.
        table_row: u32,
    },
}
