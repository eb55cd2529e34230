//! [`Devices`]: the one bundle of the cell's four devices.

use vgr_hal::{Arm, Camera, Frame, WorldPose};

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

    /// The same devices, lent: a bundle of `&mut` to each, for a run that
    /// should leave this bundle usable afterwards.
    pub fn by_ref(&mut self) -> Devices<&mut E, &mut S, &mut A, &mut G> {
        Devices {
            eye: &mut self.eye,
            side: &mut self.side,
            arm: &mut self.arm,
            gripper: &mut self.gripper,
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

impl<E: Camera, S: Camera, A, G> Devices<E, S, A, G> {
    /// One frame from the eye camera, hardware errors wrapped (no retry).
    pub fn capture_eye(&mut self) -> Result<Frame, Error> {
        self.eye
            .capture()
            .map_err(|e| Error::hardware(Device::EyeCamera, e))
    }

    /// One frame from the side camera, hardware errors wrapped (no retry).
    pub fn capture_side(&mut self) -> Result<Frame, Error> {
        self.side
            .capture()
            .map_err(|e| Error::hardware(Device::SideCamera, e))
    }
}
