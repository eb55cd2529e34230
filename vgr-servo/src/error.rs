use thiserror::Error;
use vgr_kinematics::KinematicsError;

/// What went wrong in a servo or positioner step.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ServoError {
    /// A measured or desired feature, or a pose, was NaN or infinite.
    #[error("{name} is not finite ({value})")]
    NotFinite {
        /// Which quantity.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A configuration value is outside its valid range.
    #[error("invalid servo configuration {name}: {reason}")]
    InvalidConfig {
        /// Which parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The Jacobian or a computed-kinematics model failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] KinematicsError),
    /// The strategy needs a computed-kinematics model that was not given.
    #[error("strategy {0} needs a computed-kinematics model")]
    MissingKinematics(&'static str),
    /// `step` was called after the run had already finished.
    #[error("the positioning run has already finished")]
    Finished,
}

/// Returns `Err(NotFinite)` unless `value` is finite.
pub(crate) fn ensure_finite(name: &'static str, value: f64) -> Result<f64, ServoError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ServoError::NotFinite { name, value })
    }
}
