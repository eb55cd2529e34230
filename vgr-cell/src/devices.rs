//! [`Devices`]: the one bundle of the cell's four devices.

use vgr_hal::{Arm, Camera, ErrorKind, Frame, WorldPose};

use crate::error::{Device, Error};

/// The cell's devices: the eye-in-hand camera, the fixed side camera, the
/// arm and the gripper. Any `vgr-hal` implementation (or `&mut` to one, or
/// a `Box<dyn …>`). Positioning and calibration use the first three and
/// leave the gripper alone.
#[derive(Debug)]
pub struct Devices<E, S, A, G> {
    /// The eye-in-hand camera.
    pub eye: E,
    /// The fixed side camera (looks along world `+x`; measures `w`).
    pub side: S,
    /// The arm.
    pub arm: A,
    /// The gripper.
    pub gripper: G,
}

impl<E, S, A, G> Devices<E, S, A, G> {
    /// Bundles the four devices.
    pub fn new(eye: E, side: S, arm: A, gripper: G) -> Self {
        Self {
            eye,
            side,
            arm,
            gripper,
        }
    }
}

impl<E, S, A: Arm, G> Devices<E, S, A, G> {
    /// The arm's pose, hardware errors wrapped.
    pub fn pose(&mut self) -> Result<WorldPose, Error> {
        self.arm.pose().map_err(|e| Error::hardware(Device::Arm, e))
    }

    /// Moves the arm, hardware errors wrapped.
    pub fn move_to(&mut self, target: WorldPose) -> Result<(), Error> {
        self.arm
            .move_to(target)
            .map_err(|e| Error::hardware(Device::Arm, e))
    }
}

/// Captures a frame, retrying a timed-out capture (a dropped frame) up to
/// `retries` times; any other error, or a timeout past the retries, is the
/// device's hardware error. `on_dropped` is called once for **every**
/// capture that timed out, the last one included when it ends the
/// attempt: one rule for the positioning loop and the sorting cycle, which
/// both capture through this.
pub(crate) fn capture_retrying<C: Camera>(
    camera: &mut C,
    device: Device,
    retries: usize,
    mut on_dropped: impl FnMut(),
) -> Result<Frame, Error> {
    let mut dropped = 0;
    loop {
        match camera.capture() {
            Ok(frame) => return Ok(frame),
            Err(e) if vgr_hal::Error::kind(&e) == ErrorKind::Timeout => {
                on_dropped();
                if dropped == retries {
                    return Err(Error::hardware(device, e));
                }
                dropped += 1;
            }
            Err(e) => return Err(Error::hardware(device, e)),
        }
    }
}
