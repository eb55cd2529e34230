use vgr_hal::{Arm, Camera, WorldPose};

use crate::error::{Device, Error};

/// The devices positioning needs: the eye-in-hand camera, the fixed side
/// camera and the arm. Any `vgr-hal` implementation (or `&mut` to one).
#[derive(Debug)]
pub struct Rig<E, S, A> {
    /// The eye-in-hand camera.
    pub eye: E,
    /// The fixed side camera.
    pub side: S,
    /// The arm.
    pub arm: A,
}

impl<E: Camera, S: Camera, A: Arm> Rig<E, S, A> {
    /// Bundles the three devices.
    pub fn new(eye: E, side: S, arm: A) -> Self {
        Self { eye, side, arm }
    }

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
