use thiserror::Error;

/// Any error of the vgr cell, with its cause kept.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A vision step failed.
    #[error("vision: {0}")]
    Vision(#[from] vgr_vision::VisionError),
    /// A kinematics computation failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] vgr_kinematics::KinematicsError),
}
