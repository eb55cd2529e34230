//! Step 2 of the cycle: the positioning run onto the part, through the
//! [`Positioner`] the configuration describes, with every frame and every
//! dropped frame handed to the observer.

use std::sync::Arc;

use vgr_hal::{Arm, Camera};
use vgr_kinematics::ServoGeometry;
use vgr_servo::{PositioningOutcome, RunTrace};
use vgr_vision::VisionError;

use crate::calibration::Calibration;
use crate::config::CellConfig;
use crate::devices::Devices;
use crate::error::Error;
use crate::positioning::{
    Positioner, RunObserver, StateEstimator, TrackingEstimator, VisionEstimator,
};

impl CellConfig {
    /// The positioner this configuration describes, with `calibration`'s
    /// models: the strategy, gains and servo limits of `positioning`, the
    /// nominal cameras' geometry, the vision of `vision`, the retry counts.
    pub fn positioner(&self, calibration: &Calibration) -> Result<Positioner, Error> {
        self.positioner_with(
            calibration,
            VisionEstimator {
                eye: self.vision.target,
                side: self.vision.side,
            },
        )
    }

    /// [`CellConfig::positioner`] with another estimator (the
    /// [`TrackingEstimator`] of a tray's part).
    pub fn positioner_with(
        &self,
        calibration: &Calibration,
        estimator: impl StateEstimator + Send + Sync + 'static,
    ) -> Result<Positioner, Error> {
        let p = &self.positioning;
        // The side-camera scale at the work area: world x = 0, where the parts lie.
        let geometry = ServoGeometry::from_cameras(
            &self.eye_camera,
            &self.side_camera,
            -self.side_camera.position[0],
        )?;
        let mut positioner = Positioner::new(p.strategy, geometry, estimator)
            .with_config(p.servo)
            .with_calibration(calibration);
        if let Some(gains) = p.gains {
            positioner = positioner.with_gains(gains);
        }
        positioner.capture_retries = self.retries.capture_retries as usize;
        positioner.lost_retries = p.lost_retries;
        Ok(positioner)
    }
}

/// How positioning went, for the cycle to record.
pub(crate) struct Positioned {
    /// The run's iterations, when the loop returned.
    pub(crate) trace: Option<RunTrace>,
    /// Why the target was not measured, when the run ended with it lost
    /// or it was not measured at the end.
    pub(crate) lost_because: Option<VisionError>,
    /// `Ok` when it converged, else what ended it: a run that did not
    /// converge ([`Error::NotConverged`]), or an error of a device, the
    /// servo or the configuration.
    pub(crate) end: Result<(), Error>,
}

/// Runs positioning from the arm's current pose onto the configured goal.
pub(crate) fn position<E: Camera, S: Camera, A: Arm, G>(
    devices: &mut Devices<E, S, A, G>,
    config: &CellConfig,
    calibration: &Calibration,
    observer: impl RunObserver,
    tracker: Option<Arc<TrackingEstimator>>,
) -> Positioned {
    let positioner = match tracker {
        Some(t) => config.positioner_with(calibration, t),
        None => config.positioner(calibration),
    };
    let positioner = match positioner {
        Ok(p) => p,
        Err(e) => {
            return Positioned {
                trace: None,
                lost_because: None,
                end: Err(e),
            };
        }
    };
    let desired = positioner.default_desired(config.positioning.desired_w_px);
    let result = positioner.run_with_observer(devices, &desired, observer);
    match result {
        Ok(run) => {
            let end = match run.outcome {
                PositioningOutcome::Converged { .. } => Ok(()),
                other => Err(Error::NotConverged(other)),
            };
            Positioned {
                trace: Some(run.trace),
                lost_because: run.lost_because,
                end,
            }
        }
        Err(e) => Positioned {
            trace: None,
            lost_because: None,
            end: Err(e),
        },
    }
}
