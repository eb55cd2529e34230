//! `vgr::Error`: one error type for everything the cell and the positioning
//! loop can run into, with the cause kept.
//!
//! Hardware errors keep the device, the [`ErrorKind`] (so a caller can retry
//! a timeout or stop on a fault without knowing the device type) and the
//! device's own error as `source`. Everything else wraps the member crate's
//! typed error. To add a variant: add it here with `#[error]` text and, for a
//! member-crate error, `#[from]`; the enum is `#[non_exhaustive]`.

use thiserror::Error;
use vgr_hal::ErrorKind;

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
    /// A kinematics computation or calibration failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] vgr_kinematics::KinematicsError),
    /// The servo or positioner refused a step.
    #[error("servo: {0}")]
    Servo(#[from] vgr_servo::ServoError),
    /// A positioning run ended without converging (see
    /// [`PositioningRun::require_converged`](crate::positioning::PositioningRun::require_converged)).
    #[error("positioning: {0}")]
    Positioning(vgr_servo::Outcome),
    /// A value given to the cell or the positioning loop is invalid.
    #[error("invalid {name}: {reason}")]
    InvalidInput {
        /// Which value.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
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

    /// The hardware error kind, when this is a hardware error.
    pub fn hardware_kind(&self) -> Option<ErrorKind> {
        match self {
            Error::Hardware { kind, .. } => Some(*kind),
            _ => None,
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
        assert_eq!(e.hardware_kind(), Some(ErrorKind::Fault));
        assert_eq!(e.to_string(), "arm: fault: controller stopped");
        let source = std::error::Error::source(&e).expect("cause kept");
        assert_eq!(source.to_string(), "controller stopped");
    }
}
