use thiserror::Error;

/// What went wrong in a kinematics computation.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A value that must be finite was NaN or infinite.
    #[error("{name} is not finite ({value})")]
    NotFinite {
        /// Which quantity.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The point is behind the camera or on its focal plane.
    #[error("point is behind the camera (depth {depth} mm)")]
    BehindCamera {
        /// Depth along the optical axis, mm.
        depth: f64,
    },
    /// The interaction matrix is (near) singular at this state.
    #[error("interaction matrix is singular at this state (|det| = {determinant:e})")]
    Singular {
        /// The determinant that was too small.
        determinant: f64,
    },
    /// Calibration samples do not determine the model.
    #[error("degenerate calibration data: {0}")]
    Degenerate(String),
    /// The state lies outside the domain a learned model was trained on.
    #[error("image state outside the training domain: {axis} = {value} not in [{min}, {max}]")]
    OutOfDomain {
        /// Which input axis.
        axis: &'static str,
        /// The value given.
        value: f64,
        /// Domain lower bound.
        min: f64,
        /// Domain upper bound.
        max: f64,
    },
    /// Training the neural calibration failed.
    #[error("neural calibration: {0}")]
    Network(String),
}

/// Returns `Err(NotFinite)` unless `value` is finite.
pub(crate) fn ensure_finite(name: &'static str, value: f64) -> Result<f64, KinematicsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(KinematicsError::NotFinite { name, value })
    }
}
