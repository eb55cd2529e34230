//! The cell's calibration run: servo onto a calibration part, record the
//! linear calibration's grid (§4.1) and the neural calibration's two-box set
//! (§6.2) with the real devices, and fit both.

use std::sync::Arc;

use vgr_hal::{Arm, Camera};
use vgr_kinematics::{
    CalibrationSample, ImageState, LinearCalibration, NeuralCalibration, NeuralConfig,
    TwoBoxWorkspace, WorldPose,
};

use super::Calibrations;
use super::config::CellConfig;
use super::error::CellError;
use super::position;
use crate::positioning::{GridSpec, ReferenceSearch, Rig, find_reference, record_samples};

/// What the calibration run records and fits.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationPlan {
    /// How the reference pose is found (servoing to a tight tolerance).
    pub reference: ReferenceSearch,
    /// The linear calibration's grid around the reference. Default 7 × 7 × 5
    /// over ±40 mm in x, y and ±60 mm in z.
    pub grid: GridSpec,
    /// The neural calibration's two-box set, relative to the reference pose.
    /// Default: the thesis' boxes with 400 + 200 points (a fifth of the
    /// thesis' 3000, which keeps a calibration run at a few seconds).
    pub two_box: Option<TwoBoxWorkspace>,
    /// The network and its training.
    pub neural: NeuralConfig,
}

impl Default for CalibrationPlan {
    fn default() -> Self {
        let mut two_box = TwoBoxWorkspace::default();
        two_box.upper.count = 400;
        two_box.lower.count = 200;
        Self {
            reference: ReferenceSearch::default(),
            grid: GridSpec::default(),
            two_box: Some(two_box),
            neural: NeuralConfig::default(),
        }
    }
}

/// What the calibration run did.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationReport {
    /// The pose at which the calibration part is seen at the desired state.
    pub reference_pose: WorldPose,
    /// The state measured there.
    pub reference_state: ImageState,
    /// Samples the linear calibration was fitted on.
    pub linear_samples: usize,
    /// Samples the network was trained on (0 without a two-box plan).
    pub neural_samples: usize,
    /// Poses skipped (outside the envelope, or the part not found).
    pub skipped: usize,
    /// Training epochs and final error of the network.
    pub neural_training: Option<(usize, f64)>,
}

/// Runs the calibration on the part in front of the cell (it must stay put):
/// finds the reference by visual servoing to the configured goal, records,
/// fits. The arm ends at the reference pose.
pub fn calibrate<E: Camera, S: Camera, A: Arm>(
    rig: &mut Rig<E, S, A>,
    config: &CellConfig,
    plan: &CalibrationPlan,
) -> Result<(Calibrations, CalibrationReport), CellError> {
    config.validate()?;
    let positioner = position::positioner(config, &Calibrations::default())?
        .with_strategy(vgr_servo::Strategy::VisualServo);
    let desired = positioner.default_desired(config.positioning.desired_w_px);
    let (reference_pose, reference_state) =
        find_reference(&positioner, rig, &desired, &plan.reference)?;
    let as_samples = |offsets: &[vgr_kinematics::WorldOffset],
                      rig: &mut Rig<E, S, A>|
     -> Result<(Vec<CalibrationSample>, usize), CellError> {
        let recording = record_samples(&positioner, rig, reference_pose, reference_state, offsets)?;
        let samples = recording
            .samples
            .iter()
            .map(|s| CalibrationSample::new(s.pose, s.state))
            .collect();
        Ok((samples, recording.skipped))
    };
    let (grid, mut skipped) = as_samples(&plan.grid.offsets()?, rig)?;
    let linear = LinearCalibration::fit(&grid, &desired)?;
    let mut calibrations = Calibrations {
        linear: Some(Arc::new(linear)),
        neural: None,
    };
    let mut neural_samples = 0;
    let mut neural_training = None;
    if let Some(two_box) = &plan.two_box {
        let offsets: Vec<_> = two_box
            .sample(&reference_pose)?
            .iter()
            .map(|p| reference_pose.offset_to(p))
            .collect();
        let (samples, s) = as_samples(&offsets, rig)?;
        skipped += s;
        neural_samples = samples.len();
        let neural = NeuralCalibration::fit(&samples, &desired, &plan.neural)?;
        neural_training = Some((neural.report().epochs, neural.report().final_error));
        calibrations.neural = Some(Arc::new(neural));
    }
    Ok((
        calibrations,
        CalibrationReport {
            reference_pose,
            reference_state,
            linear_samples: grid.len(),
            neural_samples,
            skipped,
            neural_training,
        },
    ))
}
