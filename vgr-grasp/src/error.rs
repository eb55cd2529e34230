use thiserror::Error;

/// Why a plan could not even be attempted.
///
/// A plan that runs but finds no acceptable grasp is not an error: it returns
/// a [`crate::PlanReport`] with `grasp: None` and the rejection counts.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GraspError {
    /// A [`crate::Gripper`] field is out of range.
    #[error("invalid gripper {field}: {reason}")]
    InvalidGripper {
        /// Which field.
        field: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// A [`crate::PlannerConfig`] field is out of range.
    #[error("invalid planner config {field}: {reason}")]
    InvalidConfig {
        /// Which field.
        field: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// A grasp given to [`crate::verify_grasp`] is not one (non-finite contacts).
    #[error("invalid grasp: {reason}")]
    InvalidGrasp {
        /// What is wrong with it.
        reason: String,
    },
    /// The centroid has a NaN or infinite coordinate.
    #[error("centroid ({u}, {v}) is not finite")]
    InvalidCentroid {
        /// u (column), px.
        u: f64,
        /// v (row), px.
        v: f64,
    },
    /// The image is too small to hold a part with two opposite contacts.
    #[error("boundary image {width}×{height} is too small (needs at least 3×3)")]
    ImageTooSmall {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// The image holds no boundary pixel (no part, or a part without edges).
    #[error("boundary image has no boundary pixels")]
    NoBoundary,
    /// The obstacle mask is not the size of the boundary image.
    #[error("obstacle mask {obstacles:?} does not match the boundary image {image:?}")]
    ObstacleSize {
        /// The obstacle mask's width and height, px.
        obstacles: (u32, u32),
        /// The boundary image's, px.
        image: (u32, u32),
    },
}

/// Checks a parameter is finite and at least `min`.
pub(crate) fn check_min(
    value: f64,
    min: f64,
    field: &'static str,
    wrap: fn(&'static str, String) -> GraspError,
) -> Result<(), GraspError> {
    if !value.is_finite() {
        return Err(wrap(field, format!("{value} is not finite")));
    }
    if value < min {
        return Err(wrap(field, format!("{value} is below {min}")));
    }
    Ok(())
}

pub(crate) fn gripper_error(field: &'static str, reason: String) -> GraspError {
    GraspError::InvalidGripper { field, reason }
}

pub(crate) fn config_error(field: &'static str, reason: String) -> GraspError {
    GraspError::InvalidConfig { field, reason }
}
