//! The positioning loop over `vgr-hal`: cameras → vision → hybrid positioner
//! → arm (thesis §4, §8.1).
//!
//! * [`StateEstimator`]: two frames → [`ImageState`](vgr_kinematics::ImageState);
//!   [`VisionEstimator`] is the vgr-vision one.
//! * [`Positioner`]: strategy, gains, limits and models; [`Positioner::run`]
//!   drives the [`Devices`](crate::Devices) until the hybrid positioner
//!   finishes and returns a [`PositioningRun`] with every iteration.
//!
//! The calibration routine that fits the models a positioner uses is
//! [`record_and_fit`](crate::record_and_fit).

mod estimate;
mod run;

pub use estimate::{
    SPLIT_CORE_LEVELS, Sighting, StateEstimator, TrackingEstimator, VisionEstimator,
};
pub use run::{CycleTime, FrameView, Positioner, PositioningRun, RunObserver};
