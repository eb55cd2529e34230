//! The calibration routine (thesis §4.1, §6.2): find the reference pose by
//! servoing onto the desired state, move the arm through the linear grid and
//! the two-box set around it recording what the cameras see, and fit both
//! computed kinematics.

use std::sync::Arc;

use vgr_hal::{Arm, Camera, WorldPose};
use vgr_kinematics::{
    CalibrationSample, ImageState, LinearCalibration, NeuralCalibration, NeuralConfig, SampleBox,
    SideCamera, TwoBoxWorkspace,
};
use vgr_servo::{ServoConfig, SideDepthScaling, Strategy};

use super::rig::Rig;
use super::run::Positioner;
use crate::error::Error;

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
                return Err(Error::InvalidInput {
                    name: "calibration grid",
                    reason: format!("axis {axis}: [{lo}, {hi}] with {n} points"),
                });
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
pub fn find_reference<E: Camera, S: Camera, A: Arm>(
    positioner: &Positioner,
    rig: &mut Rig<E, S, A>,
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
    let run = servo.run(rig, desired)?.require_converged()?;
    let frames = search.frames.max(1);
    let mut sum = nalgebra::Vector4::zeros();
    let mut count = 0usize;
    for _ in 0..frames {
        if let Ok(state) = positioner.measure(rig)?.2 {
            sum += state.to_vector();
            count += 1;
        }
    }
    if count == 0 {
        return Err(Error::Positioning(vgr_servo::Outcome::TargetLost {
            iterations: run.iterations(),
        }));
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
pub fn record_samples<E: Camera, S: Camera, A: Arm>(
    positioner: &Positioner,
    rig: &mut Rig<E, S, A>,
    poses: &[WorldPose],
) -> Result<(Vec<CalibrationSample>, usize), Error> {
    let mut samples = Vec::with_capacity(poses.len());
    let mut skipped = 0;
    for target in poses {
        if !target.is_finite() || !positioner.config.envelope.contains(target) {
            skipped += 1;
            continue;
        }
        rig.move_to(*target)?;
        let pose = rig.pose()?;
        match positioner.measure(rig)?.2 {
            Ok(state) => samples.push(CalibrationSample::new(pose, state)),
            Err(_) => skipped += 1,
        }
    }
    Ok((samples, skipped))
}

/// Both computed kinematics, fitted on a rig, with what they were fitted from.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The pose at which the target showed the desired state.
    pub reference_pose: WorldPose,
    /// The state measured there.
    pub reference_state: ImageState,
    /// The state both models were fitted for.
    pub desired: ImageState,
    /// The linear calibration.
    pub linear: Arc<LinearCalibration>,
    /// The neural calibration.
    pub neural: Arc<NeuralCalibration>,
    /// The grid samples.
    pub linear_samples: Vec<CalibrationSample>,
    /// The two-box samples.
    pub network_samples: Vec<CalibrationSample>,
    /// Planned poses that were skipped (outside the envelope or not measurable).
    pub skipped: usize,
    /// The side-camera perspective correction for these models.
    pub side_depth: Option<SideDepthScaling>,
}

impl Calibration {
    /// The whole routine: reference, grid, two-box set, both fits; the arm
    /// ends at the reference pose. The target must be in view and must not
    /// move during the routine.
    ///
    /// Errors: device errors, a reference search that does not converge
    /// (`Positioning`), and fits that fail (`Kinematics`, e.g. too few samples).
    pub fn record_and_fit<E: Camera, S: Camera, A: Arm>(
        positioner: &Positioner,
        rig: &mut Rig<E, S, A>,
        desired: &ImageState,
        plan: &CalibrationPlan,
    ) -> Result<Self, Error> {
        let (reference_pose, reference_state) =
            find_reference(positioner, rig, desired, &plan.reference)?;
        let grid = plan.grid.poses(&reference_pose)?;
        let (linear_samples, skipped_grid) = record_samples(positioner, rig, &grid)?;
        let boxes = plan.two_box.sample(&reference_pose)?;
        let (network_samples, skipped_boxes) = record_samples(positioner, rig, &boxes)?;
        rig.move_to(reference_pose)?;
        let side_depth = plan.side_camera_x.map(|side_camera_x| {
            let o = positioner.geometry.mount_offset;
            let (sin, cos) = reference_pose.theta.sin_cos();
            SideDepthScaling {
                side_camera_x,
                reference_target_x: reference_pose.x + cos * o[0] - sin * o[1],
                camera_offset: [o[0], o[1]],
            }
        });
        let linear = LinearCalibration::fit(&linear_samples, desired)?;
        let neural = NeuralCalibration::fit(&network_samples, desired, &plan.neural)?;
        Ok(Self {
            reference_pose,
            reference_state,
            desired: *desired,
            linear: Arc::new(linear),
            neural: Arc::new(neural),
            linear_samples,
            network_samples,
            skipped: skipped_grid + skipped_boxes,
            side_depth,
        })
    }

    /// `base` with both models, their side-camera correction and `strategy`
    /// (and its gain preset).
    pub fn positioner(&self, base: &Positioner, strategy: Strategy) -> Positioner {
        let mut p = base
            .clone()
            .with_strategy(strategy)
            .with_linear(self.linear.clone())
            .with_neural(self.neural.clone());
        p.side_depth = self.side_depth;
        p
    }
}
