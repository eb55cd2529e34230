use thiserror::Error;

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
}
