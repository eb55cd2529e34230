//! Errors of the cell's own computations (configuration, geometry). What
//! happens to a part — sorted, lost, a failed grasp, a hardware fault — is an
//! [`Outcome`](super::Outcome), not an error.

use thiserror::Error;
use vgr_kinematics::KinematicsError;

/// What was wrong with a cell configuration or computation.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CellError {
    /// A configuration value is outside its valid range.
    #[error("invalid cell configuration: {name}: {reason}")]
    InvalidConfig {
        /// Which parameter (its TOML path).
        name: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A geometric conversion had no answer (a plane behind the camera,
    /// coinciding grasp contacts, a non-finite value).
    #[error("cell geometry: {0}")]
    Geometry(String),
    /// A vision computation failed on the frame it was given.
    #[error("vision: {0}")]
    Vision(#[from] vgr_vision::VisionError),
    /// The grasp planner refused its input.
    #[error("grasp planning: {0}")]
    Grasp(#[from] vgr_grasp::GraspError),
    /// The positioning loop or the calibration routine failed (a device
    /// error, a servo that did not converge on the reference).
    #[error("positioning: {0}")]
    Positioning(#[from] crate::Error),
    /// A camera-model computation failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] KinematicsError),
    /// The configuration text is not valid TOML for a [`CellConfig`](super::CellConfig).
    #[cfg(feature = "serde")]
    #[error("cell configuration TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// The configuration file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

impl CellError {
    pub(crate) fn config(name: impl Into<String>, reason: impl Into<String>) -> Self {
        CellError::InvalidConfig {
            name: name.into(),
            reason: reason.into(),
        }
    }
}
