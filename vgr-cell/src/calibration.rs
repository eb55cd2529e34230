//! The calibration routine (thesis §4.1, §6.2): find the reference pose by
//! servoing onto the desired state, move the arm through the linear grid and
//! the two-box set around it recording what the cameras see, and fit both
//! computed kinematics. [`Calibration`] is what the hybrid strategies use;
//! [`CalibrationReport`] is the whole run that produced it.

use std::sync::Arc;

use vgr_hal::{Arm, Camera, WorldPose};
use vgr_kinematics::{
    CalibrationSample, ComputedKinematics, ImageState, LinearCalibration, NeuralCalibration,
    NeuralConfig, SampleBox, SideCamera, TwoBoxWorkspace,
};
use vgr_servo::{ServoConfig, SideDepthScaling, Strategy};

use crate::config::CellConfig;
use crate::devices::Devices;
use crate::error::Error;
use crate::geometry::part_top_height;
use crate::positioning::Positioner;

/// A computed-kinematics model, shared by the cell, its positioners and
/// their clones.
pub type SharedKinematics = Arc<dyn ComputedKinematics + Send + Sync>;

/// The computed kinematics the hybrid strategies use for their first move,
/// with the side-camera correction they were fitted with.
///
/// `Calibration::default()` has no model: enough for
/// [`Strategy::VisualServo`]. [`calibrate`] fits both on the cell's own
/// devices; a model fitted elsewhere (loaded from a file) can be set directly.
#[derive(Default, Clone)]
pub struct Calibration {
    /// The linear look-and-move calibration (§4.1): the look-and-move hybrid's
    /// model, and the neural hybrid's fallback outside the network's domain.
    pub linear: Option<SharedKinematics>,
    /// The neural calibration (§6.2): the neural hybrid's model.
    pub neural: Option<SharedKinematics>,
    /// The side-camera perspective correction of the computed move, for the
    /// models above (see [`SideDepthScaling`]).
    pub side_depth: Option<SideDepthScaling>,
}

impl std::fmt::Debug for Calibration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Calibration")
            .field("linear", &self.linear.is_some())
            .field("neural", &self.neural.is_some())
            .field("side_depth", &self.side_depth)
            .finish()
    }
}

impl Calibration {
    /// Checks that `strategy` has its model: the look-and-move hybrid needs
    /// `linear`, the neural hybrid `neural`.
    pub fn check_for(&self, strategy: Strategy) -> Result<(), Error> {
        match strategy {
            Strategy::LookAndMoveHybrid if self.linear.is_none() => Err(Error::config(
                "positioning.strategy",
                "the look-and-move hybrid needs a linear calibration",
            )),
            Strategy::NeuralHybrid if self.neural.is_none() => Err(Error::config(
                "positioning.strategy",
                "the neural hybrid needs a neural calibration",
            )),
            _ => Ok(()),
        }
    }
}

/// The fitted models themselves, typed: what a [`Calibration`] is made of,
/// in a form that can be saved and loaded (feature `serde`), and that a
/// recording keeps so a replay runs with the recorded models.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationModels {
    /// The linear look-and-move calibration.
    pub linear: Option<LinearCalibration>,
    /// The neural calibration.
    pub neural: Option<NeuralCalibration>,
    /// The side-camera correction they were fitted with.
    pub side_depth: Option<SideDepthScaling>,
}

impl CalibrationModels {
    /// The calibration these models make.
    pub fn calibration(&self) -> Calibration {
        Calibration {
            linear: self.linear.map(|m| Arc::new(m) as SharedKinematics),
            neural: self.neural.clone().map(|m| Arc::new(m) as SharedKinematics),
            side_depth: self.side_depth,
        }
    }
}

/// A regular grid of tool positions relative to the reference pose (§4.1):
/// `points[i]` values evenly spaced over `[min[i], max[i]]` mm per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GridSpec {
    /// Lower corner `(x, y, z)`, mm.
    pub min: [f64; 3],
    /// Upper corner `(x, y, z)`, mm.
    pub max: [f64; 3],
    /// Points per axis (at least 1; 1 means the lower corner only).
    pub points: [usize; 3],
}

impl Default for GridSpec {
    /// ±30 mm in x, ±20 mm in y (the target stays in view at the grasping
    /// height), 0 to 100 mm above the reference; 7 × 5 × 5 points.
    fn default() -> Self {
        Self {
            min: [-30.0, -20.0, 0.0],
            max: [30.0, 20.0, 100.0],
            points: [7, 5, 5],
        }
    }
}

impl GridSpec {
    /// The grid's poses around `base` (x fastest), at the base heading.
    pub fn poses(&self, base: &WorldPose) -> Result<Vec<WorldPose>, Error> {
        let mut axes: Vec<Vec<f64>> = Vec::with_capacity(3);
        for axis in 0..3 {
            let (lo, hi, n) = (self.min[axis], self.max[axis], self.points[axis]);
            if !(lo.is_finite() && hi.is_finite()) || lo > hi || n == 0 || n > 1000 {
                return Err(Error::config(
                    "calibration grid",
                    format!("axis {axis}: [{lo}, {hi}] with {n} points"),
                ));
            }
            axes.push(if n == 1 {
                vec![lo]
            } else {
                (0..n)
                    .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                    .collect()
            });
        }
        let mut out = Vec::with_capacity(axes.iter().map(Vec::len).product());
        for &z in &axes[2] {
            for &y in &axes[1] {
                for &x in &axes[0] {
                    out.push(WorldPose::new(
                        base.x + x,
                        base.y + y,
                        base.z + z,
                        base.theta,
                    ));
                }
            }
        }
        Ok(out)
    }
}

/// How the routine finds the reference pose.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferenceSearch {
    /// Servo tolerance for the reference, px (tighter than a grasp run's).
    pub tolerance_px: f64,
    /// Servo iterations allowed.
    pub max_iterations: usize,
    /// Frames averaged for the reference state.
    pub frames: usize,
}

impl Default for ReferenceSearch {
    fn default() -> Self {
        Self {
            tolerance_px: 1.0,
            max_iterations: 40,
            frames: 5,
        }
    }
}

/// What to record and how to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationPlan {
    /// How the reference pose is found.
    pub reference: ReferenceSearch,
    /// The linear calibration's grid.
    pub grid: GridSpec,
    /// The network's training poses.
    pub two_box: TwoBoxWorkspace,
    /// The network and its training.
    pub neural: NeuralConfig,
    /// World `x` of the side camera (nominal), mm, for the perspective
    /// correction of the computed move ([`SideDepthScaling`]); `None` turns
    /// the correction off.
    pub side_camera_x: Option<f64>,
}

impl Default for CalibrationPlan {
    /// The default grid, the default network, and the thesis' two boxes
    /// (2 × 1.5 in wide box of 2000 points over a 0.75 × 0.75 in column of
    /// 1000) with their heights fitted to the default simulated side camera:
    /// it sees the fingertips only up to about 110 mm above the 155 px
    /// grasping height, so the column spans 0–105 mm and the wide box
    /// 45–105 mm above the reference (the thesis: 0–127 and 51–127 mm).
    fn default() -> Self {
        let base = TwoBoxWorkspace::default();
        Self {
            reference: ReferenceSearch::default(),
            grid: GridSpec::default(),
            two_box: TwoBoxWorkspace {
                upper: SampleBox {
                    size: [base.upper.size[0], base.upper.size[1], 60.0],
                    center: [0.0, 0.0, 75.0],
                    count: base.upper.count,
                },
                lower: SampleBox {
                    size: [base.lower.size[0], base.lower.size[1], 105.0],
                    center: [0.0, 0.0, 52.5],
                    count: base.lower.count,
                },
                seed: base.seed,
            },
            neural: NeuralConfig::default(),
            side_camera_x: Some(SideCamera::default().position[0]),
        }
    }
}

/// Servoes onto `desired` with pure visual servoing and the tighter
/// tolerance of `search`, then averages the measured state over several
/// frames. Returns the reference pose and state.
pub fn find_reference<E: Camera, S: Camera, A: Arm, G>(
    positioner: &Positioner,
    devices: &mut Devices<E, S, A, G>,
    desired: &ImageState,
    search: &ReferenceSearch,
) -> Result<(WorldPose, ImageState), Error> {
    let config = ServoConfig {
        tolerance_px: search.tolerance_px,
        max_iterations: search.max_iterations,
        // Noise near a 1 px tolerance makes the RMS wander: not divergence.
        diverging_after: search.max_iterations,
        ..positioner.config
    };
    let servo = positioner
        .clone()
        .with_strategy(Strategy::VisualServo)
        .with_config(config);
    let run = servo.run(devices, desired)?.require_converged()?;
    let frames = search.frames.max(1);
    let mut sum = nalgebra::Vector4::zeros();
    let mut count = 0usize;
    for _ in 0..frames {
        if let Ok(state) = positioner.measure(devices)?.2 {
            sum += state.to_vector();
            count += 1;
        }
    }
    if count == 0 {
        return Err(Error::NotConverged(
            vgr_servo::PositioningOutcome::TargetLost {
                iterations: run.iterations(),
            },
        ));
    }
    Ok((
        run.final_pose,
        ImageState::from_vector(&(sum / count as f64)),
    ))
}

/// Moves the arm to every pose and measures there. Poses outside the
/// positioner's envelope are skipped without moving, poses where the target
/// or the gap cannot be measured are skipped after moving. Returns the
/// samples and the number skipped; the arm is left at the last pose.
pub fn record_samples<E: Camera, S: Camera, A: Arm, G>(
    positioner: &Positioner,
    devices: &mut Devices<E, S, A, G>,
    poses: &[WorldPose],
) -> Result<(Vec<CalibrationSample>, usize), Error> {
    let mut samples = Vec::with_capacity(poses.len());
    let mut skipped = 0;
    for target in poses {
        if !target.is_finite() || !positioner.config.envelope.contains(target) {
            skipped += 1;
            continue;
        }
        devices.move_to(*target)?;
        let pose = devices.pose()?;
        match positioner.measure(devices)?.2 {
            Ok(state) => samples.push(CalibrationSample::new(pose, state)),
            Err(_) => skipped += 1,
        }
    }
    Ok((samples, skipped))
}

/// A whole calibration run: the [`Calibration`] it produced and what it was
/// fitted from.
#[derive(Debug, Clone)]
pub struct CalibrationReport {
    /// The models, ready for the cell or a [`Positioner`].
    pub calibration: Calibration,
    /// The pose at which the target showed the desired state.
    pub reference_pose: WorldPose,
    /// The state measured there.
    pub reference_state: ImageState,
    /// The state both models were fitted for.
    pub desired: ImageState,
    /// The linear calibration (the same model as `calibration.linear`).
    pub linear: Arc<LinearCalibration>,
    /// The neural calibration (the same model as `calibration.neural`).
    pub neural: Arc<NeuralCalibration>,
    /// The grid samples.
    pub linear_samples: Vec<CalibrationSample>,
    /// The two-box samples.
    pub network_samples: Vec<CalibrationSample>,
    /// Planned poses that were skipped (outside the envelope or not measurable).
    pub skipped: usize,
}

impl CalibrationReport {
    /// The fitted models, typed (to save them, or to record them).
    pub fn models(&self) -> CalibrationModels {
        CalibrationModels {
            linear: Some(*self.linear),
            neural: Some((*self.neural).clone()),
            side_depth: self.calibration.side_depth,
        }
    }
}

/// The whole routine: reference, grid, two-box set, both fits; the arm ends
/// at the reference pose. The target must be in view and must not move
/// during the routine.
///
/// Errors: device errors, a reference search that does not converge
/// ([`Error::NotConverged`]), and fits that fail ([`Error::Kinematics`], e.g.
/// too few samples).
pub fn record_and_fit<E: Camera, S: Camera, A: Arm, G>(
    positioner: &Positioner,
    devices: &mut Devices<E, S, A, G>,
    desired: &ImageState,
    plan: &CalibrationPlan,
) -> Result<CalibrationReport, Error> {
    let (reference_pose, reference_state) =
        find_reference(positioner, devices, desired, &plan.reference)?;
    let grid = plan.grid.poses(&reference_pose)?;
    let (linear_samples, skipped_grid) = record_samples(positioner, devices, &grid)?;
    let boxes = plan.two_box.sample(&reference_pose)?;
    let (network_samples, skipped_boxes) = record_samples(positioner, devices, &boxes)?;
    devices.move_to(reference_pose)?;
    let side_depth = plan.side_camera_x.map(|side_camera_x| {
        let o = positioner.geometry.mount_offset;
        let (sin, cos) = reference_pose.theta.sin_cos();
        SideDepthScaling {
            side_camera_x,
            reference_target_x: reference_pose.x + cos * o[0] - sin * o[1],
            camera_offset: [o[0], o[1]],
        }
    });
    let linear = Arc::new(LinearCalibration::fit(&linear_samples, desired)?);
    let neural = Arc::new(NeuralCalibration::fit(
        &network_samples,
        desired,
        &plan.neural,
    )?);
    Ok(CalibrationReport {
        calibration: Calibration {
            linear: Some(linear.clone()),
            neural: Some(neural.clone()),
            side_depth,
        },
        reference_pose,
        reference_state,
        desired: *desired,
        linear,
        neural,
        linear_samples,
        network_samples,
        skipped: skipped_grid + skipped_boxes,
    })
}

/// The calibration plan the sorting cell uses by default: the full plan
/// with the two-box set cut to a fifth (400 + 200 poses instead of the
/// thesis' 2000 + 1000), which keeps a calibration run to a few seconds; the
/// network still reaches the thesis' training error on it.
pub fn quick_calibration_plan() -> CalibrationPlan {
    let mut plan = CalibrationPlan::default();
    plan.two_box.upper.count = 400;
    plan.two_box.lower.count = 200;
    plan
}

/// Runs the calibration on the part in front of the cell (it must stay put)
/// for the configured goal state, with the positioner the configuration
/// describes. The arm ends at the reference pose.
pub fn calibrate<E: Camera, S: Camera, A: Arm, G>(
    devices: &mut Devices<E, S, A, G>,
    config: &CellConfig,
    plan: &CalibrationPlan,
) -> Result<CalibrationReport, Error> {
    config.validate()?;
    let positioner = config.positioner(&Calibration::default())?;
    let desired = positioner.default_desired(config.positioning.desired_w_px);
    record_and_fit(&positioner, devices, &desired, plan)
}

/// Measures [`MotionConfig::grasp_correction_mm`](crate::MotionConfig) on a
/// part whose centre on the table is known (`part_xy`, world mm; e.g. a cup
/// placed on a fixture): from the arm's current pose (ideally the
/// calibration's reference pose, where the part is centred as in every
/// cycle), `frames` measurements of where the nominal camera model puts the
/// part are averaged, and the difference to the known place is returned in
/// the tool frame.
pub fn measure_grasp_correction<E: Camera, S: Camera, A: Arm, G>(
    devices: &mut Devices<E, S, A, G>,
    config: &CellConfig,
    part_xy: [f64; 2],
    frames: usize,
) -> Result<[f64; 2], Error> {
    config.validate()?;
    if !(part_xy[0].is_finite() && part_xy[1].is_finite()) {
        return Err(Error::config(
            "part_xy",
            format!("must be finite, got {part_xy:?}"),
        ));
    }
    let positioner = config.positioner(&Calibration::default())?;
    let pose = devices.pose()?;
    let (mut sum, mut n) = ([0.0, 0.0], 0usize);
    for _ in 0..frames.max(1) {
        let Ok(state) = positioner.measure(devices)?.2 else {
            continue;
        };
        let top = part_top_height(&config.side_camera, &config.eye_camera, &pose, state.w)?;
        let seen = config
            .eye_camera
            .backproject_to_plane(&pose, state.u, state.v, top)?;
        sum[0] += part_xy[0] - seen.x;
        sum[1] += part_xy[1] - seen.y;
        n += 1;
    }
    if n == 0 {
        return Err(Error::Geometry(
            "the calibration part was not measurable in any frame".into(),
        ));
    }
    let (ex, ey) = (sum[0] / n as f64, sum[1] / n as f64);
    let (sin, cos) = pose.theta.sin_cos();
    Ok([cos * ex + sin * ey, -sin * ex + cos * ey])
}
