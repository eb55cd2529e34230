//! [`Error`]: the one error of the cell, the positioning loop and the
//! calibration routine, with the cause kept.
//!
//! Hardware errors keep the device, the [`ErrorKind`] (so a caller can retry
//! a timeout or stop on a fault without knowing the device type) and the
//! device's own error as `source`. Everything else wraps the member crate's
//! typed error. What happens to a *part* (sorted, lost, a failed grasp) is a
//! [`CycleOutcome`](crate::CycleOutcome); the outcomes that end in a failure
//! keep the [`Error`] that caused it.

use thiserror::Error;
use vgr_hal::ErrorKind;
use vgr_servo::PositioningOutcome;

/// A device of the cell; which one an [`Error::Hardware`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Device {
    /// The eye-in-hand camera.
    EyeCamera,
    /// The fixed side camera.
    SideCamera,
    /// The arm.
    Arm,
    /// The gripper.
    Gripper,
}

impl std::fmt::Display for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Device::EyeCamera => "eye-in-hand camera",
            Device::SideCamera => "side camera",
            Device::Arm => "arm",
            Device::Gripper => "gripper",
        })
    }
}

/// Any error of the vgr cell, with its cause kept.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A device reported an error.
    #[error("{device}: {kind}: {source}")]
    Hardware {
        /// The device.
        device: Device,
        /// What kind of failure it was.
        kind: ErrorKind,
        /// The device's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    /// A vision step failed.
    #[error("vision: {0}")]
    Vision(#[from] vgr_vision::VisionError),
    /// The grasp planner refused its input.
    #[error("grasp planning: {0}")]
    Grasp(#[from] vgr_grasp::GraspError),
    /// A kinematics computation or calibration failed (a camera model, a
    /// fit, a model asked outside its domain).
    #[error("kinematics: {0}")]
    Kinematics(#[from] vgr_kinematics::KinematicsError),
    /// The servo or the hybrid positioner refused a step or a setting.
    #[error("servo: {0}")]
    Servo(#[from] vgr_servo::ServoError),
    /// A positioning run ended without converging: not converged in its
    /// iterations, diverging, unsafe, or the target lost.
    #[error("positioning: {0}")]
    NotConverged(PositioningOutcome),
    /// A geometric conversion had no answer (a plane behind the camera,
    /// coinciding grasp contacts, a non-finite value).
    #[error("geometry: {0}")]
    Geometry(String),
    /// A configuration value or argument is invalid.
    #[error("invalid {name}: {reason}")]
    InvalidConfig {
        /// Which value (its TOML path for a [`CellConfig`](crate::CellConfig) field).
        name: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The configuration text is not valid TOML for a [`CellConfig`](crate::CellConfig).
    #[cfg(feature = "serde")]
    #[error("cell configuration TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// A file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// Wraps a device error, keeping its kind.
    pub fn hardware<E: vgr_hal::Error>(device: Device, error: E) -> Self {
        Error::Hardware {
            device,
            kind: error.kind(),
            source: Box::new(error),
        }
    }

    /// The device and hardware error kind, when this is a hardware error.
    pub fn hardware_kind(&self) -> Option<(Device, ErrorKind)> {
        match self {
            Error::Hardware { device, kind, .. } => Some((*device, *kind)),
            _ => None,
        }
    }

    /// The positioning outcome, when this is a run that did not converge.
    pub fn positioning_outcome(&self) -> Option<&PositioningOutcome> {
        match self {
            Error::NotConverged(outcome) => Some(outcome),
            _ => None,
        }
    }

    pub(crate) fn config(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidConfig {
            name: name.into(),
            reason: reason.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("controller stopped")]
    struct Stopped;

    impl vgr_hal::Error for Stopped {
        fn kind(&self) -> ErrorKind {
            ErrorKind::Fault
        }
    }

    #[test]
    fn hardware_errors_keep_device_kind_and_cause() {
        let e = Error::hardware(Device::Arm, Stopped);
        assert_eq!(e.hardware_kind(), Some((Device::Arm, ErrorKind::Fault)));
        assert_eq!(e.to_string(), "arm: fault: controller stopped");
        let source = std::error::Error::source(&e).expect("cause kept");
        assert_eq!(source.to_string(), "controller stopped");
    }

    #[test]
    fn a_run_that_did_not_converge_keeps_its_outcome() {
        let e = Error::NotConverged(PositioningOutcome::TargetLost { iterations: 4 });
        assert!(matches!(
            e.positioning_outcome(),
            Some(PositioningOutcome::TargetLost { iterations: 4 })
        ));
        assert_eq!(e.hardware_kind(), None);
    }
}
