//! The simulator's error type and its mapping to [`vgr_hal::ErrorKind`].

use thiserror::Error;
use vgr_hal::ErrorKind;
use vgr_kinematics::KinematicsError;

/// What went wrong in the simulated cell.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A value that must be finite was NaN or infinite.
    #[error("{name} is not finite ({value})")]
    NotFinite {
        /// Which quantity.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A commanded pose lies outside the arm's workspace; the arm did not move.
    #[error("{axis} = {value} is outside the workspace [{min}, {max}]")]
    OutOfWorkspace {
        /// Which axis (`x`, `y`, `z`, `theta`).
        axis: &'static str,
        /// The commanded value.
        value: f64,
        /// Workspace lower bound.
        min: f64,
        /// Workspace upper bound.
        max: f64,
    },
    /// A dropped frame: the camera did not deliver in time.
    #[error("{camera} camera: frame {sequence} dropped (timeout)")]
    Timeout {
        /// Which camera.
        camera: &'static str,
        /// The sequence number the lost frame would have had.
        sequence: u64,
    },
    /// A device fault (an injected arm fault, for instance).
    #[error("{device} fault: {reason}")]
    Fault {
        /// Which device.
        device: &'static str,
        /// What happened.
        reason: String,
    },
    /// An outline that does not describe a real 2-D region.
    #[error("invalid outline: {0}")]
    InvalidOutline(String),
    /// A part definition that is not physical (height, name, ...).
    #[error("invalid part {name}: {reason}")]
    InvalidPart {
        /// Which property.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// A part placed (partly) outside the table.
    #[error("part at ({x}, {y}) does not lie entirely on the table")]
    OffTable {
        /// Requested x, mm.
        x: f64,
        /// Requested y, mm.
        y: f64,
    },
    /// No part with this id is on the table.
    #[error("no part with id {0} on the table")]
    UnknownPart(u64),
    /// A configuration value out of range.
    #[error("invalid configuration {name}: {reason}")]
    InvalidConfig {
        /// Which parameter.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The camera model rejected a computation.
    #[error("camera model: {0}")]
    Kinematics(#[from] KinematicsError),
}

impl vgr_hal::Error for SimError {
    fn kind(&self) -> ErrorKind {
        match self {
            SimError::OutOfWorkspace { .. } => ErrorKind::OutOfWorkspace,
            SimError::Timeout { .. } => ErrorKind::Timeout,
            SimError::Fault { .. } => ErrorKind::Fault,
            _ => ErrorKind::Other,
        }
    }
}

/// `Err(NotFinite)` unless `value` is finite.
pub(crate) fn ensure_finite(name: &'static str, value: f64) -> Result<f64, SimError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SimError::NotFinite { name, value })
    }
}
