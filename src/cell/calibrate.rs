//! The cell's calibration run, through the positioning module's routine
//! ([`crate::positioning::Calibration::record_and_fit`]): servo onto a
//! calibration part, record the linear grid (§4.1) and the two-box set (§6.2)
//! with the cell's own devices, fit both, and hand the models to the cell.

use vgr_hal::{Arm, Camera};

use super::Calibrations;
use super::config::CellConfig;
use super::error::CellError;
use super::position;
use crate::positioning::{Calibration, CalibrationPlan, Rig};

/// The calibration plan the sorting cell uses by default: the positioning
/// module's plan with the two-box set cut to a fifth (400 + 200 poses instead
/// of the thesis' 2000 + 1000), which keeps a calibration run to a few
/// seconds; the network still reaches the thesis' training error on it.
pub fn quick_calibration_plan() -> CalibrationPlan {
    let mut plan = CalibrationPlan::default();
    plan.two_box.upper.count = 400;
    plan.two_box.lower.count = 200;
    plan
}

/// Runs the calibration on the part in front of the cell (it must stay put)
/// for the configured goal state, and returns the cell's calibrations with
/// the full record of the run. The arm ends at the reference pose.
pub fn calibrate<E: Camera, S: Camera, A: Arm>(
    rig: &mut Rig<E, S, A>,
    config: &CellConfig,
    plan: &CalibrationPlan,
) -> Result<(Calibrations, Calibration), CellError> {
    config.validate()?;
    let positioner = position::positioner(config, &Calibrations::default())?;
    let desired = positioner.default_desired(config.positioning.desired_w_px);
    let run = Calibration::record_and_fit(&positioner, rig, &desired, plan)?;
    let calibrations = Calibrations {
        linear: Some(run.linear.clone()),
        neural: Some(run.neural.clone()),
    };
    Ok((calibrations, run))
}
