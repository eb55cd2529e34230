//! The hybrid positioner (thesis §4, Fig. 11): one computed-kinematics move,
//! then PD servoing with the high gains (Coarse) and the low gains (Fine)
//! until the error is within tolerance.
//!
//! A pure state machine: the caller measures, the positioner decides, the
//! caller moves. Every iteration is recorded.

use vgr_kinematics::{ComputedKinematics, ImageState, KinematicsError, WorldOffset, WorldPose};

use crate::config::limit_offset;
use crate::error::{ServoError, ensure_finite};
use crate::jacobian::FeatureJacobian;
use crate::pd::{FeatureError, PdServo, Phase, check_state};

/// How the positioner gets onto the target (thesis §8.1.2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Strategy {
    /// PD servoing from the start, no computed move.
    VisualServo,
    /// One move from the linear calibration (§4.1), then servoing.
    LookAndMoveHybrid,
    /// One move from the neural calibration (§6.2), then servoing; the
    /// linear calibration stands in where the network refuses the state.
    NeuralHybrid,
}

impl Strategy {
    /// All three, in the thesis' table order.
    pub const ALL: [Strategy; 3] = [
        Strategy::VisualServo,
        Strategy::LookAndMoveHybrid,
        Strategy::NeuralHybrid,
    ];

    /// A short human name, as in the thesis' tables.
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::VisualServo => "Visual Servo",
            Strategy::LookAndMoveHybrid => "Look and Move Hybrid",
            Strategy::NeuralHybrid => "Neural Net Hybrid",
        }
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One measurement handed to the positioner.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Measurement {
    /// The tool pose the arm reports.
    pub pose: WorldPose,
    /// The measured image state, `None` when the target was not found.
    pub state: Option<ImageState>,
    /// Time since the run started, s (simulated or real; only recorded).
    pub time_s: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PositioningOutcome {
    /// Within tolerance on every controlled axis.
    Converged {
        /// Moves commanded (the computed move included).
        iterations: usize,
        /// The error at the end.
        error: FeatureError,
    },
    /// The iteration limit was reached first.
    NotConverged {
        /// Moves commanded.
        iterations: usize,
        /// The last error measured.
        error: FeatureError,
    },
    /// No measurement: the target was not found in the image.
    TargetLost {
        /// Moves commanded before it was lost.
        iterations: usize,
    },
    /// The RMS error grew over several consecutive servo steps.
    Diverging {
        /// Moves commanded.
        iterations: usize,
        /// The last error measured.
        error: FeatureError,
    },
    /// The next command would have left the workspace envelope; it was not sent.
    Unsafe {
        /// Moves commanded before it.
        iterations: usize,
        /// The pose that was refused.
        rejected: WorldPose,
    },
}

impl PositioningOutcome {
    /// True for [`PositioningOutcome::Converged`].
    pub fn is_converged(&self) -> bool {
        matches!(self, PositioningOutcome::Converged { .. })
    }

    /// Moves commanded during the run.
    pub fn iterations(&self) -> usize {
        match *self {
            PositioningOutcome::Converged { iterations, .. }
            | PositioningOutcome::NotConverged { iterations, .. }
            | PositioningOutcome::TargetLost { iterations }
            | PositioningOutcome::Diverging { iterations, .. }
            | PositioningOutcome::Unsafe { iterations, .. } => iterations,
        }
    }

    /// The last measured error, when there was one.
    pub fn error(&self) -> Option<FeatureError> {
        match *self {
            PositioningOutcome::Converged { error, .. }
            | PositioningOutcome::NotConverged { error, .. }
            | PositioningOutcome::Diverging { error, .. } => Some(error),
            PositioningOutcome::TargetLost { .. } | PositioningOutcome::Unsafe { .. } => None,
        }
    }

    /// A short name: `converged`, `not converged`, `target lost`, `diverging`, `unsafe`.
    pub fn name(&self) -> &'static str {
        match self {
            PositioningOutcome::Converged { .. } => "converged",
            PositioningOutcome::NotConverged { .. } => "not converged",
            PositioningOutcome::TargetLost { .. } => "target lost",
            PositioningOutcome::Diverging { .. } => "diverging",
            PositioningOutcome::Unsafe { .. } => "unsafe",
        }
    }
}

impl std::fmt::Display for PositioningOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} after {} moves", self.name(), self.iterations())?;
        if let Some(e) = self.error() {
            write!(f, " (RMS error {:.2} px)", e.rms_px())?;
        }
        if let PositioningOutcome::Unsafe { rejected, .. } = self {
            write!(
                f,
                " (refused pose x {:.1}, y {:.1}, z {:.1}, θ {:.3})",
                rejected.x, rejected.y, rejected.z, rejected.theta
            )?;
        }
        Ok(())
    }
}

/// What the caller should do next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NextStep {
    /// Move the tool to `target`, then observe again.
    Move {
        /// Commanded tool pose.
        target: WorldPose,
        /// The phase that produced it.
        phase: Phase,
    },
    /// The run is over.
    Finished(PositioningOutcome),
}

/// Which model made the computed move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum KinematicsSource {
    /// The strategy's own model.
    Primary,
    /// The fallback, after the primary refused the state.
    Fallback,
}

/// One iteration of a run: what was measured and what was commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct IterationRecord {
    /// 0 for the first measurement.
    pub index: usize,
    /// The phase that handled this measurement ([`Phase::Converged`] on the last
    /// record of a converged run).
    pub phase: Phase,
    /// The pose the arm reported.
    pub measured_pose: WorldPose,
    /// The measured image state (`None` when the target was lost).
    pub state: Option<ImageState>,
    /// Per-axis error `s − s*` (`None` when the target was lost).
    pub error: Option<FeatureError>,
    /// The pose commanded in answer (`None` on the last record).
    pub commanded: Option<WorldPose>,
    /// For the computed move: which model made it.
    pub source: Option<KinematicsSource>,
    /// Time since the run started, s.
    pub time_s: f64,
}

impl IterationRecord {
    /// The RMS pixel error of this measurement, if there was one.
    pub fn rms_px(&self) -> Option<f64> {
        self.error.map(|e| e.rms_px())
    }
}

/// The whole record of a run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunTrace {
    /// The strategy used.
    pub strategy: Strategy,
    /// The desired image state.
    pub desired: ImageState,
    /// Every iteration, in order.
    pub records: Vec<IterationRecord>,
    /// How the run ended (`None` while it is still going).
    pub outcome: Option<PositioningOutcome>,
}

impl RunTrace {
    /// The RMS pixel error of each measurement, in order (lost frames skipped).
    pub fn rms_history(&self) -> Vec<f64> {
        self.records.iter().filter_map(|r| r.rms_px()).collect()
    }

    /// The RMS error of the first measurement.
    pub fn initial_rms(&self) -> Option<f64> {
        self.records.first().and_then(IterationRecord::rms_px)
    }

    /// True when the computed move came from the fallback model.
    pub fn used_fallback(&self) -> bool {
        self.records
            .iter()
            .any(|r| r.source == Some(KinematicsSource::Fallback))
    }
}

type Model<'k> = Box<dyn ComputedKinematics + 'k>;

/// Corrects the computed move's `dz` for the side camera's perspective.
///
/// `w` is measured in side-camera pixels, whose size in mm grows with the
/// target's distance from that camera (it looks along world `+x`). A
/// calibration recorded with the target at one `x` turns a `w` error into
/// millimetres at that distance; for a target elsewhere the same pixels
/// mean `D / D_ref` times as much (`D` the target's distance from the side
/// camera), so `dz` is scaled by that ratio. Without it a target 70 mm
/// nearer or farther leaves about 12 % of the height error after the
/// computed move (measured: 10–12 px of `w` from 90 px starts).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SideDepthScaling {
    /// World `x` of the side camera's optical centre, mm.
    pub side_camera_x: f64,
    /// World `x` of the target while the calibration was recorded, mm.
    pub reference_target_x: f64,
    /// The eye-in-hand camera's offset from the tool point, tool frame
    /// `(x, y)`, mm: at the goal the target lies under the camera.
    pub camera_offset: [f64; 2],
}

impl SideDepthScaling {
    /// The factor `D / D_ref` for a move ending at `goal` (1 when either
    /// distance is not in front of the camera or not finite).
    pub fn factor(&self, goal: &WorldPose) -> f64 {
        let (sin, cos) = goal.theta.sin_cos();
        let target_x = goal.x + cos * self.camera_offset[0] - sin * self.camera_offset[1];
        let depth = target_x - self.side_camera_x;
        let reference = self.reference_target_x - self.side_camera_x;
        let factor = depth / reference;
        if depth > 1.0 && reference > 1.0 && factor.is_finite() {
            factor
        } else {
            1.0
        }
    }
}

/// The hybrid positioner: one computed move, then PD servoing.
///
/// The calibrations answer "the offset that brings the target to the state
/// they were calibrated for" (the *reference* state, by default the desired
/// one). When the desired state differs, the positioner adds the Jacobian
/// step `J⁻¹(s_ref)·(s* − s_ref)` to the computed move.
///
/// ```
/// use nalgebra::{Matrix4, Vector4};
/// use vgr_kinematics::{ImageState, WorldPose};
/// use vgr_servo::{
///     ConstantJacobian, NextStep, GainSchedule, HybridPositioner, Measurement, PdServo,
///     ServoConfig, Strategy,
/// };
///
/// let j = Matrix4::from_diagonal(&Vector4::new(-2.0, 2.0, -1.5, 1.0));
/// let servo = PdServo::new(
///     ConstantJacobian::from_interaction(&j)?,
///     GainSchedule::for_strategy(Strategy::VisualServo),
///     ServoConfig::default(),
/// )?;
/// let desired = ImageState::new(320.0, 240.0, 155.0, 0.0);
/// let mut positioner = HybridPositioner::visual_servo(servo, desired);
/// // A linear plant: the target sits where the state is desired at pose 0.
/// let mut pose = WorldPose::new(-30.0, 20.0, 220.0, 0.0);
/// loop {
///     let s = ImageState::new(320.0 - 2.0 * pose.x, 240.0 + 2.0 * pose.y, 155.0 - 1.5 * (pose.z - 200.0), 0.0);
///     match positioner.step(Measurement { pose, state: Some(s), time_s: 0.0 })? {
///         NextStep::Move { target, .. } => pose = target,
///         NextStep::Finished(outcome) => {
///             assert!(outcome.is_converged());
///             break;
///         }
///     }
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct HybridPositioner<'k, J> {
    strategy: Strategy,
    servo: PdServo<J>,
    primary: Option<Model<'k>>,
    fallback: Option<Model<'k>>,
    reference: Option<ImageState>,
    side_scaling: Option<SideDepthScaling>,
    trace: RunTrace,
    moves: usize,
    rising: usize,
    last_servo_rms: Option<f64>,
}

impl<J> std::fmt::Debug for HybridPositioner<'_, J> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HybridPositioner")
            .field("strategy", &self.strategy)
            .field("moves", &self.moves)
            .field("outcome", &self.trace.outcome)
            .finish_non_exhaustive()
    }
}

impl<'k, J: FeatureJacobian> HybridPositioner<'k, J> {
    /// A positioner for `strategy`; hybrids need [`HybridPositioner::with_kinematics`].
    pub fn new(strategy: Strategy, servo: PdServo<J>, desired: ImageState) -> Self {
        Self {
            strategy,
            servo,
            primary: None,
            fallback: None,
            reference: None,
            side_scaling: None,
            trace: RunTrace {
                strategy,
                desired,
                records: Vec::new(),
                outcome: None,
            },
            moves: 0,
            rising: 0,
            last_servo_rms: None,
        }
    }

    /// Pure visual servoing.
    pub fn visual_servo(servo: PdServo<J>, desired: ImageState) -> Self {
        Self::new(Strategy::VisualServo, servo, desired)
    }

    /// The look-and-move hybrid over `linear`.
    pub fn look_and_move(
        servo: PdServo<J>,
        desired: ImageState,
        linear: impl ComputedKinematics + 'k,
    ) -> Self {
        Self::new(Strategy::LookAndMoveHybrid, servo, desired).with_kinematics(linear)
    }

    /// The neural hybrid over `neural`, falling back to `linear` out of domain.
    pub fn neural(
        servo: PdServo<J>,
        desired: ImageState,
        neural: impl ComputedKinematics + 'k,
        linear: impl ComputedKinematics + 'k,
    ) -> Self {
        Self::new(Strategy::NeuralHybrid, servo, desired)
            .with_kinematics(neural)
            .with_fallback(linear)
    }

    /// Sets the model of the computed move.
    pub fn with_kinematics(mut self, model: impl ComputedKinematics + 'k) -> Self {
        self.primary = Some(Box::new(model));
        self
    }

    /// Sets the model used when the primary refuses a state as out of domain.
    pub fn with_fallback(mut self, model: impl ComputedKinematics + 'k) -> Self {
        self.fallback = Some(Box::new(model));
        self
    }

    /// Declares the image state the calibrations were fitted for, when it is
    /// not the desired state.
    pub fn with_reference_state(mut self, reference: ImageState) -> Self {
        self.reference = Some(reference);
        self
    }

    /// Scales the computed move's `dz` for the side camera's perspective
    /// (see [`SideDepthScaling`]).
    pub fn with_side_depth_scaling(mut self, scaling: SideDepthScaling) -> Self {
        self.side_scaling = Some(scaling);
        self
    }

    /// The strategy.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// The record so far.
    pub fn trace(&self) -> &RunTrace {
        &self.trace
    }

    /// The record, consuming the positioner.
    pub fn into_trace(self) -> RunTrace {
        self.trace
    }

    /// The outcome, once the run has finished.
    pub fn outcome(&self) -> Option<PositioningOutcome> {
        self.trace.outcome
    }

    /// Handles one measurement and decides the next move.
    ///
    /// Errors (the run is not changed, the caller may measure again):
    /// a non-finite pose, time or image state (`NotFinite`); a hybrid without
    /// a model (`MissingKinematics`); a model or Jacobian failure that no
    /// fallback covers (`Kinematics`); a call after the run ended (`Finished`).
    pub fn step(&mut self, observation: Measurement) -> Result<NextStep, ServoError> {
        if self.trace.outcome.is_some() {
            return Err(ServoError::Finished);
        }
        let Measurement {
            pose,
            state,
            time_s,
        } = observation;
        for (name, value) in [
            ("pose x", pose.x),
            ("pose y", pose.y),
            ("pose z", pose.z),
            ("pose theta", pose.theta),
            ("time", time_s),
        ] {
            ensure_finite(name, value)?;
        }
        let index = self.trace.records.len();
        let Some(state) = state else {
            let outcome = PositioningOutcome::TargetLost {
                iterations: self.moves,
            };
            return Ok(self.finish(index, pose, None, None, time_s, Phase::Coarse, outcome));
        };
        check_state("measured", &state)?;
        let desired = self.trace.desired;
        let error = FeatureError::between(&state, &desired);
        let rms = error.rms_px();

        if self.servo.within_tolerance(&error) {
            let outcome = PositioningOutcome::Converged {
                iterations: self.moves,
                error,
            };
            return Ok(self.finish(
                index,
                pose,
                Some(state),
                Some(error),
                time_s,
                Phase::Converged,
                outcome,
            ));
        }
        if self.moves >= self.servo.config().max_iterations {
            let outcome = PositioningOutcome::NotConverged {
                iterations: self.moves,
                error,
            };
            return Ok(self.finish(
                index,
                pose,
                Some(state),
                Some(error),
                time_s,
                self.current_phase(&error),
                outcome,
            ));
        }

        let computed = self.moves == 0 && self.strategy != Strategy::VisualServo;
        let (offset, phase, source) = if computed {
            let (offset, source) = self.computed_offset(&state, &pose)?;
            (offset, Phase::LookAndMove, Some(source))
        } else {
            self.servo.set_heading(pose.theta);
            let command = self.servo.step(&state, &desired)?;
            (command.offset, command.phase, None)
        };

        // Divergence: compare servo measurements only (the computed move is no
        // servo step).
        if !computed {
            if let Some(last) = self.last_servo_rms {
                if rms > last {
                    self.rising += 1;
                } else {
                    self.rising = 0;
                }
            }
            self.last_servo_rms = Some(rms);
            if self.rising >= self.servo.config().diverging_after {
                let outcome = PositioningOutcome::Diverging {
                    iterations: self.moves,
                    error,
                };
                return Ok(self.finish(
                    index,
                    pose,
                    Some(state),
                    Some(error),
                    time_s,
                    phase,
                    outcome,
                ));
            }
        }

        let target = pose + offset;
        if !self.servo.config().envelope.contains(&target) {
            let outcome = PositioningOutcome::Unsafe {
                iterations: self.moves,
                rejected: target,
            };
            return Ok(self.finish(
                index,
                pose,
                Some(state),
                Some(error),
                time_s,
                phase,
                outcome,
            ));
        }
        if computed {
            // The computed move was not commanded by the PD law: no derivative
            // across it.
            self.servo.reset();
        }
        self.trace.records.push(IterationRecord {
            index,
            phase,
            measured_pose: pose,
            state: Some(state),
            error: Some(error),
            commanded: Some(target),
            source,
            time_s,
        });
        self.moves += 1;
        Ok(NextStep::Move { target, phase })
    }

    fn current_phase(&self, error: &FeatureError) -> Phase {
        if self.servo.gains().is_fine(error.u, error.v) {
            Phase::Fine
        } else {
            Phase::Coarse
        }
    }

    /// The computed-kinematics move for `state`, with the fallback and the
    /// reference correction applied, shortened to the computed-move limit.
    fn computed_offset(
        &self,
        state: &ImageState,
        pose: &WorldPose,
    ) -> Result<(WorldOffset, KinematicsSource), ServoError> {
        let heading = pose.theta;
        let primary = self
            .primary
            .as_ref()
            .ok_or(ServoError::MissingKinematics(self.strategy.name()))?;
        let (mut offset, source) = match primary.target_offset(state) {
            Ok(offset) => (offset, KinematicsSource::Primary),
            Err(KinematicsError::OutOfDomain { .. }) if self.fallback.is_some() => {
                let fallback = self
                    .fallback
                    .as_ref()
                    .ok_or(ServoError::MissingKinematics(self.strategy.name()))?;
                (fallback.target_offset(state)?, KinematicsSource::Fallback)
            }
            Err(e) => return Err(e.into()),
        };
        if !offset.is_finite() {
            return Err(ServoError::NotFinite {
                name: "computed offset",
                value: f64::NAN,
            });
        }
        if let Some(reference) = self.reference {
            let desired = self.trace.desired;
            let inverse = self
                .servo
                .jacobian()
                .inverse_jacobian(&reference, heading)?;
            let delta = desired.to_vector() - reference.to_vector();
            let correction = inverse * delta;
            offset = WorldOffset::from_vector(&(offset.to_vector() + correction));
        }
        let config = self.servo.config();
        if !config.control_theta {
            offset.dtheta = 0.0;
        }
        if let Some(scaling) = self.side_scaling {
            offset.dz *= scaling.factor(&(*pose + offset));
        }
        let (offset, _) = limit_offset(offset, config.max_computed_move_mm, std::f64::consts::PI);
        Ok((offset, source))
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &mut self,
        index: usize,
        pose: WorldPose,
        state: Option<ImageState>,
        error: Option<FeatureError>,
        time_s: f64,
        phase: Phase,
        outcome: PositioningOutcome,
    ) -> NextStep {
        self.trace.records.push(IterationRecord {
            index,
            phase,
            measured_pose: pose,
            state,
            error,
            commanded: None,
            source: None,
            time_s,
        });
        self.trace.outcome = Some(outcome);
        NextStep::Finished(outcome)
    }
}
