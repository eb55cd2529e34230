//! Step 2 of the cycle: the positioning run onto the part, through the
//! [`Positioner`] the configuration describes, with every frame handed on
//! and every dropped frame counted.

use vgr_hal::{Arm, Camera, ErrorKind, ErrorType, Frame};
use vgr_kinematics::ServoGeometry;
use vgr_servo::{PositioningOutcome, RunTrace};
use vgr_vision::VisionError;

use crate::calibration::Calibration;
use crate::config::CellConfig;
use crate::devices::Devices;
use crate::error::{Device, Error};
use crate::positioning::{FrameView, Positioner, VisionEstimator};

impl CellConfig {
    /// The positioner this configuration describes, with `calibration`'s
    /// models: the strategy, gains and servo limits of `positioning`, the
    /// nominal cameras' geometry, the vision of `vision`, the retry counts.
    pub fn positioner(&self, calibration: &Calibration) -> Result<Positioner, Error> {
        let p = &self.positioning;
        // The side-camera scale at the work area: world x = 0, where the parts lie.
        let geometry = ServoGeometry::from_cameras(
            &self.eye_camera,
            &self.side_camera,
            -self.side_camera.position[0],
        )?;
        let mut positioner = Positioner::new(
            p.strategy,
            geometry,
            VisionEstimator {
                eye: self.vision.target,
                side: self.vision.side,
            },
        )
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

/// A camera that counts its timeouts, so the record can list every dropped
/// frame the positioning loop retried.
struct Counting<'a, C> {
    camera: &'a mut C,
    timeouts: usize,
}

impl<C: Camera> ErrorType for Counting<'_, C> {
    type Error = C::Error;
}

impl<C: Camera> Camera for Counting<'_, C> {
    fn capture(&mut self) -> Result<Frame, Self::Error> {
        let result = self.camera.capture();
        if let Err(e) = &result
            && vgr_hal::Error::kind(e) == ErrorKind::Timeout
        {
            self.timeouts += 1;
        }
        result
    }
}

/// How positioning went, for the cycle to record.
pub(crate) struct Positioned {
    /// The run's iterations, when the loop returned.
    pub(crate) trace: Option<RunTrace>,
    /// Timeouts retried, per camera.
    pub(crate) dropped: [(Device, usize); 2],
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
    mut on_frame: impl FnMut(FrameView<'_>),
) -> Positioned {
    let positioner = match config.positioner(calibration) {
        Ok(p) => p,
        Err(e) => {
            return Positioned {
                trace: None,
                dropped: [(Device::EyeCamera, 0), (Device::SideCamera, 0)],
                lost_because: None,
                end: Err(e),
            };
        }
    };
    let desired = positioner.default_desired(config.positioning.desired_w_px);
    let mut counting = Devices::new(
        Counting {
            camera: &mut devices.eye,
            timeouts: 0,
        },
        Counting {
            camera: &mut devices.side,
            timeouts: 0,
        },
        &mut devices.arm,
        (),
    );
    let result = positioner.run_observed(&mut counting, &desired, &mut on_frame);
    let dropped = [
        (Device::EyeCamera, counting.eye.timeouts),
        (Device::SideCamera, counting.side.timeouts),
    ];
    match result {
        Ok(run) => {
            let end = match run.outcome {
                PositioningOutcome::Converged { .. } => Ok(()),
                other => Err(Error::NotConverged(other)),
            };
            Positioned {
                trace: Some(run.trace),
                dropped,
                lost_because: run.lost_because,
                end,
            }
        }
        Err(e) => Positioned {
            trace: None,
            dropped,
            lost_because: None,
            end: Err(e),
        },
    }
}
