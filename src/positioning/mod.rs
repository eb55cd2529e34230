//! The positioning loop over `vgr-hal`: cameras → vision → hybrid positioner
//! → arm (thesis §4, §8.1), and the calibration routine that records and fits
//! both computed kinematics (§4.1, §6.2).
//!
//! * [`Rig`]: the eye-in-hand camera, the side camera and the arm.
//! * [`StateEstimator`]: two frames → [`ImageState`](vgr_kinematics::ImageState);
//!   [`VisionEstimator`] is the vgr-vision one.
//! * [`Positioner`]: strategy, gains, limits and models; [`Positioner::run`]
//!   drives the rig until the hybrid positioner finishes and returns a
//!   [`PositioningRun`] with every iteration.
//! * [`Calibration::record_and_fit`]: the calibration routine (reference by
//!   servoing, the linear grid and the two-box set recorded by moving the
//!   arm, both fits); [`Calibration::positioner`] hands out positioners that
//!   use the fitted models.

mod calibrate;
mod estimate;
mod rig;
mod run;

pub use calibrate::{
    Calibration, CalibrationPlan, GridSpec, ReferenceSearch, find_reference, record_samples,
};
pub use estimate::{StateEstimator, VisionEstimator};
pub use rig::Rig;
pub use run::{CycleTime, FrameView, Positioner, PositioningRun, SharedKinematics};
