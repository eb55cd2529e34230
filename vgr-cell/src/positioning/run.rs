//! [`Positioner::run`]: the measure → decide → move loop.

use std::sync::Arc;

use image::GrayImage;
use vgr_hal::{Arm, Camera, Frame, WorldPose};
use vgr_kinematics::{ImageState, ServoGeometry};
use vgr_servo::{
    FeatureJacobian, GainSchedule, HybridPositioner, Measurement, NextStep, PdServo,
    PositioningOutcome, RunTrace, ServoConfig, SideDepthScaling, Strategy,
};
use vgr_vision::VisionError;

use super::estimate::StateEstimator;
use crate::calibration::{Calibration, SharedKinematics};
use crate::devices::{Devices, capture_retrying};
use crate::error::{Device, Error};

/// How long one iteration takes, for the time column of the records when
/// the cameras' frames carry no timestamps (the positioner itself has no
/// clock; with timestamps, as from the simulator, those are used and only
/// `process_s` is added). The defaults give the thesis' pace of roughly
/// 1.5 Hz for short moves.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CycleTime {
    /// Capturing both frames, s.
    pub capture_s: f64,
    /// Vision and control, s.
    pub process_s: f64,
    /// Starting and settling one move, s.
    pub settle_s: f64,
    /// Tool speed, mm/s.
    pub speed_mm_s: f64,
    /// Turning speed, rad/s.
    pub speed_rad_s: f64,
}

impl Default for CycleTime {
    fn default() -> Self {
        Self {
            capture_s: 0.1,
            process_s: 0.05,
            settle_s: 0.3,
            speed_mm_s: 200.0,
            speed_rad_s: 1.5,
        }
    }
}

impl CycleTime {
    /// Time for a move from `from` to `to`, s.
    pub fn move_s(&self, from: &WorldPose, to: &WorldPose) -> f64 {
        let o = from.offset_to(to);
        let travel = (o.dx * o.dx + o.dy * o.dy + o.dz * o.dz).sqrt() / self.speed_mm_s;
        let turn = o.dtheta.abs() / self.speed_rad_s;
        self.settle_s + travel.max(turn)
    }
}

/// The frames of one iteration, handed to [`Positioner::run_observed`]'s
/// observer (for frame sequences such as the thesis' Figs. 31–33).
#[derive(Debug, Clone, Copy)]
pub struct FrameView<'a> {
    /// 0 for the first measurement.
    pub index: usize,
    /// The arm's pose when the frames were taken.
    pub pose: WorldPose,
    /// The eye-in-hand frame.
    pub eye: &'a GrayImage,
    /// The side-camera frame.
    pub side: &'a GrayImage,
    /// What was measured in them (`None`: target not found).
    pub state: Option<ImageState>,
}

/// What a positioning run reports while it runs
/// ([`Positioner::run_with_observer`]): each iteration's frames, and each
/// dropped frame (a capture that timed out).
pub trait RunObserver {
    /// The frames of one iteration.
    fn frame(&mut self, view: FrameView<'_>);

    /// A capture of `device` timed out (it was retried, or was the last
    /// allowed and ended the run).
    fn frame_dropped(&mut self, device: Device) {
        let _ = device;
    }

    /// The run ended with an error (a device, a refused step) after these
    /// iterations; the trace's `outcome` is `None`. Called once, just
    /// before the run returns the error, so the iterations are not lost.
    fn interrupted(&mut self, trace: RunTrace) {
        let _ = trace;
    }
}

/// A closure over the frames alone, as a [`RunObserver`].
struct FramesOnly<F>(F);

impl<F: FnMut(FrameView<'_>)> RunObserver for FramesOnly<F> {
    fn frame(&mut self, view: FrameView<'_>) {
        (self.0)(view)
    }
}

/// How [`Positioner::drive`] ended, for the [`PositioningRun`].
struct RunEnd {
    outcome: PositioningOutcome,
    pose: WorldPose,
    elapsed_s: f64,
    lost_because: Option<VisionError>,
}

/// The record of one positioning run.
#[derive(Debug)]
pub struct PositioningRun {
    /// Every iteration and the outcome.
    pub trace: RunTrace,
    /// How the run ended.
    pub outcome: PositioningOutcome,
    /// The arm's pose at the end.
    pub final_pose: WorldPose,
    /// Simulated seconds (see [`CycleTime`]).
    pub elapsed_s: f64,
    /// Why the target could not be measured, when the run ended `TargetLost`.
    pub lost_because: Option<VisionError>,
}

impl PositioningRun {
    /// True when the run converged.
    pub fn is_converged(&self) -> bool {
        self.outcome.is_converged()
    }

    /// Moves commanded (the computed move included).
    pub fn iterations(&self) -> usize {
        self.outcome.iterations()
    }

    /// This run if it converged, otherwise [`Error::NotConverged`] with its outcome.
    pub fn require_converged(self) -> Result<Self, Error> {
        if self.is_converged() {
            Ok(self)
        } else {
            Err(Error::NotConverged(self.outcome))
        }
    }
}

/// Everything a positioning run needs besides the devices: the strategy,
/// the servo's gains, limits and geometry, the calibrations, the vision.
///
/// Cloning is cheap: the models and the estimator are shared.
///
/// ```no_run
/// # fn demo<E: vgr_hal::Camera, S: vgr_hal::Camera, A: vgr_hal::Arm, G>(
/// #     devices: &mut vgr_cell::Devices<E, S, A, G>,
/// #     estimator: impl vgr_cell::positioning::StateEstimator + Send + Sync + 'static,
/// # ) -> Result<(), vgr_cell::Error> {
/// use vgr_cell::positioning::Positioner;
/// use vgr_kinematics::ServoGeometry;
/// use vgr_servo::Strategy;
///
/// let positioner = Positioner::new(Strategy::VisualServo, ServoGeometry::default(), estimator);
/// let run = positioner.run(devices, &positioner.default_desired(155.0))?;
/// println!("{} in {:.1} s", run.outcome, run.elapsed_s);
/// # Ok(()) }
/// ```
#[derive(Clone)]
pub struct Positioner {
    /// The strategy.
    pub strategy: Strategy,
    /// The gain schedule (by default the strategy's preset).
    pub gains: GainSchedule,
    /// Tolerances and limits.
    pub config: ServoConfig,
    /// The controller's nominal geometry (its Jacobian).
    pub geometry: ServoGeometry,
    /// The simulated-time model.
    pub cycle: CycleTime,
    /// Recaptures of a frame that timed out before the run fails.
    pub capture_retries: usize,
    /// Recaptures when the target is not found before the run ends `TargetLost`.
    pub lost_retries: usize,
    /// The state the calibrations were fitted for, when it differs from the
    /// desired state.
    pub reference: Option<ImageState>,
    /// The side-camera perspective correction of the computed move (set by
    /// [`Positioner::with_calibration`]).
    pub side_depth: Option<SideDepthScaling>,
    linear: Option<SharedKinematics>,
    neural: Option<SharedKinematics>,
    estimator: Arc<dyn StateEstimator + Send + Sync>,
}

impl std::fmt::Debug for Positioner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Positioner")
            .field("strategy", &self.strategy)
            .field("gains", &self.gains)
            .field("config", &self.config)
            .field("geometry", &self.geometry)
            .field("linear", &self.linear.is_some())
            .field("neural", &self.neural.is_some())
            .finish_non_exhaustive()
    }
}

impl Positioner {
    /// A positioner with the strategy's gain preset and default limits.
    pub fn new(
        strategy: Strategy,
        geometry: ServoGeometry,
        estimator: impl StateEstimator + Send + Sync + 'static,
    ) -> Self {
        Self {
            strategy,
            gains: GainSchedule::for_strategy(strategy),
            config: ServoConfig::default(),
            geometry,
            cycle: CycleTime::default(),
            capture_retries: 2,
            lost_retries: 1,
            reference: None,
            side_depth: None,
            linear: None,
            neural: None,
            estimator: Arc::new(estimator),
        }
    }

    /// Sets the linear (look-and-move) calibration; the neural hybrid uses it
    /// as its fallback.
    #[must_use]
    pub fn with_linear(mut self, model: SharedKinematics) -> Self {
        self.linear = Some(model);
        self
    }

    /// Sets the neural calibration.
    #[must_use]
    pub fn with_neural(mut self, model: SharedKinematics) -> Self {
        self.neural = Some(model);
        self
    }

    /// Takes the models of `calibration` and its side-camera correction.
    #[must_use]
    pub fn with_calibration(mut self, calibration: &Calibration) -> Self {
        self.linear = calibration.linear.clone();
        self.neural = calibration.neural.clone();
        self.side_depth = calibration.side_depth;
        self
    }

    /// Switches strategy, taking that strategy's gain preset.
    #[must_use]
    pub fn with_strategy(mut self, strategy: Strategy) -> Self {
        self.strategy = strategy;
        self.gains = GainSchedule::for_strategy(strategy);
        self
    }

    /// Sets the gains.
    #[must_use]
    pub fn with_gains(mut self, gains: GainSchedule) -> Self {
        self.gains = gains;
        self
    }

    /// Sets the limits.
    #[must_use]
    pub fn with_config(mut self, config: ServoConfig) -> Self {
        self.config = config;
        self
    }

    /// The grasping state of thesis §8.3: the target centred in the
    /// eye-in-hand image (the nominal principal point) and `w_px` in the side view.
    ///
    /// The thesis' 155 px suits the default simulated cell: at the side
    /// camera's 1.5 px/mm it puts the fingertips about 105–110 mm above the
    /// part top (perspective of the rim adds a little), the eye-in-hand
    /// camera then sees a 70 mm cup about 250 px across with room around it,
    /// and the fingertips stay inside the side camera's view up to about
    /// 110 mm higher, which leaves room for the calibration boxes.
    pub fn default_desired(&self, w_px: f64) -> ImageState {
        ImageState::new(self.geometry.cx, self.geometry.cy, w_px, 0.0)
    }

    /// Measures the image state with the devices' cameras (timeouts
    /// retried); the inner `Err` is the vision error when the target was not
    /// measured.
    pub fn measure<E: Camera, S: Camera, A, G>(
        &self,
        devices: &mut Devices<E, S, A, G>,
    ) -> Result<(Frame, Frame, Result<ImageState, VisionError>), Error> {
        self.measure_observed(devices, &mut FramesOnly(|_: FrameView<'_>| {}), None)
    }

    fn measure_observed<E: Camera, S: Camera, A, G>(
        &self,
        devices: &mut Devices<E, S, A, G>,
        observer: &mut impl RunObserver,
        pose: Option<&WorldPose>,
    ) -> Result<(Frame, Frame, Result<ImageState, VisionError>), Error> {
        let eye = capture_retrying(
            &mut devices.eye,
            Device::EyeCamera,
            self.capture_retries,
            || observer.frame_dropped(Device::EyeCamera),
        )?;
        let side = capture_retrying(
            &mut devices.side,
            Device::SideCamera,
            self.capture_retries,
            || observer.frame_dropped(Device::SideCamera),
        )?;
        let state = match pose {
            Some(pose) => self.estimator.estimate_at(&eye.image, &side.image, pose),
            None => self.estimator.estimate(&eye.image, &side.image),
        };
        Ok((eye, side, state))
    }

    /// Runs the loop until the hybrid positioner finishes.
    ///
    /// Errors: a device error (after retrying timeouts), an invalid gain or
    /// limit, a servo step the positioner refuses. How the run ended
    /// (converged, not converged, target lost, diverging, unsafe) is the
    /// run's [`PositioningOutcome`], not an error.
    pub fn run<E: Camera, S: Camera, A: Arm, G>(
        &self,
        devices: &mut Devices<E, S, A, G>,
        desired: &ImageState,
    ) -> Result<PositioningRun, Error> {
        self.run_observed(devices, desired, |_| {})
    }

    /// [`Positioner::run`], calling `on_frame` with each iteration's frames.
    pub fn run_observed<E: Camera, S: Camera, A: Arm, G>(
        &self,
        devices: &mut Devices<E, S, A, G>,
        desired: &ImageState,
        on_frame: impl FnMut(FrameView<'_>),
    ) -> Result<PositioningRun, Error> {
        self.run_with_observer(devices, desired, FramesOnly(on_frame))
    }

    /// [`Positioner::run`], telling `observer` each iteration's frames and
    /// each dropped frame.
    pub fn run_with_observer<E: Camera, S: Camera, A: Arm, G>(
        &self,
        devices: &mut Devices<E, S, A, G>,
        desired: &ImageState,
        mut observer: impl RunObserver,
    ) -> Result<PositioningRun, Error> {
        let servo = PdServo::new(self.geometry, self.gains, self.config)?;
        let mut positioner = HybridPositioner::new(self.strategy, servo, *desired);
        match self.strategy {
            Strategy::VisualServo => {}
            Strategy::LookAndMoveHybrid => {
                if let Some(linear) = &self.linear {
                    positioner = positioner.with_kinematics(&**linear);
                }
            }
            Strategy::NeuralHybrid => {
                if let Some(neural) = &self.neural {
                    positioner = positioner.with_kinematics(&**neural);
                }
                if let Some(linear) = &self.linear {
                    positioner = positioner.with_fallback(&**linear);
                }
            }
        }
        if let Some(reference) = self.reference {
            positioner = positioner.with_reference_state(reference);
        }
        if let Some(scaling) = self.side_depth {
            positioner = positioner.with_side_depth_scaling(scaling);
        }

        match self.drive(&mut positioner, devices, &mut observer) {
            Ok(end) => Ok(PositioningRun {
                trace: positioner.into_trace(),
                outcome: end.outcome,
                final_pose: end.pose,
                elapsed_s: end.elapsed_s,
                lost_because: end.lost_because,
            }),
            Err(e) => {
                observer.interrupted(positioner.into_trace());
                Err(e)
            }
        }
    }

    /// The measure → decide → move loop, until the positioner finishes.
    fn drive<E: Camera, S: Camera, A: Arm, G, J: FeatureJacobian>(
        &self,
        positioner: &mut HybridPositioner<'_, J>,
        devices: &mut Devices<E, S, A, G>,
        observer: &mut impl RunObserver,
    ) -> Result<RunEnd, Error> {
        // Simulated time: from the eye camera's frame clock when it has one,
        // else from the cycle model.
        let mut time = 0.0;
        let mut clock_start = None;
        let mut lost_because = None;
        loop {
            let pose = devices.pose()?;
            let mut attempt = 0;
            let state = loop {
                let (eye, side, state) = self.measure_observed(devices, observer, Some(&pose))?;
                match eye.timestamp {
                    Some(stamp) => {
                        let start = *clock_start.get_or_insert(stamp);
                        time = stamp.saturating_sub(start).as_secs_f64() + self.cycle.process_s;
                    }
                    None => time += self.cycle.capture_s + self.cycle.process_s,
                }
                observer.frame(FrameView {
                    index: positioner.trace().records.len(),
                    pose,
                    eye: &eye.image,
                    side: &side.image,
                    state: state.as_ref().ok().copied(),
                });
                match state {
                    Ok(state) => break Some(state),
                    Err(e) if attempt >= self.lost_retries => {
                        lost_because = Some(e);
                        break None;
                    }
                    Err(_) => attempt += 1,
                }
            };
            let measurement = Measurement {
                pose,
                state,
                time_s: time,
            };
            match positioner.step(measurement)? {
                NextStep::Move { target, .. } => {
                    devices.move_to(target)?;
                    if clock_start.is_none() {
                        time += self.cycle.move_s(&pose, &target);
                    }
                }
                NextStep::Finished(outcome) => {
                    if state.is_some() {
                        lost_because = None;
                    }
                    return Ok(RunEnd {
                        outcome,
                        pose,
                        elapsed_s: time,
                        lost_because,
                    });
                }
            }
        }
    }
}
