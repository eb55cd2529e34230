//! Step 2 of the cycle: the positioning run onto the part, through the
//! positioning loop of [`crate::positioning`], with every frame kept for the
//! sequence and every dropped frame recorded.

use std::sync::Arc;

use vgr_hal::{Camera, ErrorKind, ErrorType, Frame};
use vgr_kinematics::{ServoGeometry, WorldPose};
use vgr_servo::{Envelope as ServoEnvelope, Outcome as ServoOutcome, RunTrace, Strategy};

use super::config::{CellConfig, Envelope};
use super::error::CellError;
use super::record::{Device, Event, Outcome, Stage};
use super::{Calibrations, cycle::Cycle};
use crate::positioning::{Positioner, Rig, VisionEstimator};

/// A hybrid strategy needs its model.
pub(crate) fn check_calibrations(
    config: &CellConfig,
    calibrations: &Calibrations,
) -> Result<(), CellError> {
    match config.positioning.strategy {
        Strategy::VisualServo => Ok(()),
        Strategy::LookAndMoveHybrid if calibrations.linear.is_none() => Err(CellError::config(
            "positioning.strategy",
            "the look-and-move hybrid needs a linear calibration",
        )),
        Strategy::NeuralHybrid if calibrations.neural.is_none() => Err(CellError::config(
            "positioning.strategy",
            "the neural hybrid needs a neural calibration",
        )),
        _ => Ok(()),
    }
}

/// The tighter of the servo's and the cell's envelopes.
fn intersect(servo: &ServoEnvelope, cell: &Envelope) -> ServoEnvelope {
    let lo = |a: f64, b: [f64; 2]| a.max(b[0]);
    let hi = |a: f64, b: [f64; 2]| a.min(b[1]);
    ServoEnvelope {
        min: WorldPose::new(
            lo(servo.min.x, cell.x_mm),
            lo(servo.min.y, cell.y_mm),
            lo(servo.min.z, cell.z_mm),
            lo(servo.min.theta, cell.theta_rad),
        ),
        max: WorldPose::new(
            hi(servo.max.x, cell.x_mm),
            hi(servo.max.y, cell.y_mm),
            hi(servo.max.z, cell.z_mm),
            hi(servo.max.theta, cell.theta_rad),
        ),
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

/// Builds the positioner the configuration describes.
pub(crate) fn positioner(
    config: &CellConfig,
    calibrations: &Calibrations,
) -> Result<Positioner, CellError> {
    let p = &config.positioning;
    // The side-camera scale at the work area: world x = 0, where the parts lie.
    let geometry = ServoGeometry::from_cameras(
        &config.eye_camera,
        &config.side_camera,
        -config.side_camera.position[0],
    )?;
    let mut servo = p.servo;
    servo.envelope = intersect(&p.servo.envelope, &config.envelope);
    let mut positioner = Positioner::new(
        p.strategy,
        geometry,
        VisionEstimator {
            eye: config.vision.target,
            side: config.vision.side,
        },
    )
    .with_config(servo);
    if let Some(gains) = p.gains {
        positioner = positioner.with_gains(gains);
    }
    if let Some(linear) = &calibrations.linear {
        positioner = positioner.with_linear(Arc::clone(linear));
    }
    if let Some(neural) = &calibrations.neural {
        positioner = positioner.with_neural(Arc::clone(neural));
    }
    positioner.capture_retries = config.retries.capture_retries as usize;
    positioner.lost_retries = p.lost_retries;
    Ok(positioner)
}

/// Runs positioning from the arm's current pose: the trace (when the loop
/// returned one), and `Ok` when it converged, else how the cycle ends.
pub(crate) fn run<E, S, A, G>(
    cycle: &mut Cycle<'_, '_, E, S, A, G>,
) -> (Option<RunTrace>, Result<(), Outcome>)
where
    E: Camera,
    S: Camera,
    A: vgr_hal::Arm,
    G: vgr_hal::Gripper,
{
    let cell = &mut *cycle.cell;
    let positioner = match positioner(&cell.config, &cell.calibrations) {
        Ok(p) => p,
        Err(e) => {
            let reason = e.to_string();
            return (None, Err(Outcome::PositioningFailed { reason }));
        }
    };
    let desired = positioner.default_desired(cell.config.positioning.desired_w_px);
    let devices = &mut cell.devices;
    let mut rig = Rig::new(
        Counting {
            camera: &mut devices.eye,
            timeouts: 0,
        },
        Counting {
            camera: &mut devices.side,
            timeouts: 0,
        },
        &mut devices.arm,
    );
    let mut frames = Vec::new();
    let result = positioner.run_observed(&mut rig, &desired, |view| frames.push(view.eye.clone()));
    let (eye_drops, side_drops) = (rig.eye.timeouts, rig.side.timeouts);
    // The home frame that found the part is already the first servo frame.
    let skip = usize::from(!cycle.record.frames.servo.is_empty() && !frames.is_empty());
    cycle
        .record
        .frames
        .servo
        .extend(frames.into_iter().skip(skip));
    for (device, n) in [
        (Device::EyeCamera, eye_drops),
        (Device::SideCamera, side_drops),
    ] {
        for _ in 0..n {
            cycle.record.events.push(Event::FrameDropped {
                device,
                stage: Stage::Positioning,
            });
        }
    }
    match result {
        Ok(run) => {
            if let Some(e) = &run.lost_because {
                cycle.record.events.push(Event::TargetNotMeasured {
                    stage: Stage::Positioning,
                    reason: e.to_string(),
                });
            }
            let end = match run.outcome {
                ServoOutcome::Converged { .. } => Ok(()),
                ServoOutcome::TargetLost { .. } => Err(Outcome::PartLost {
                    stage: Stage::Positioning,
                }),
                other => Err(Outcome::PositioningFailed {
                    reason: other.to_string(),
                }),
            };
            (Some(run.trace), end)
        }
        Err(crate::Error::Hardware {
            device,
            kind,
            source,
        }) => (
            None,
            Err(Outcome::HardwareFault {
                device: match device {
                    crate::error::Device::EyeCamera => Device::EyeCamera,
                    crate::error::Device::SideCamera => Device::SideCamera,
                    crate::error::Device::Arm => Device::Arm,
                    _ => Device::Gripper,
                },
                kind,
                stage: Stage::Positioning,
                message: source.to_string(),
            }),
        ),
        Err(e) => (
            None,
            Err(Outcome::PositioningFailed {
                reason: e.to_string(),
            }),
        ),
    }
}
