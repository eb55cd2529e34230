//! The cell's calibration run, through the positioning module's routine
//! ([`crate::positioning::Calibration::record_and_fit`]): servo onto a
//! calibration part, record the linear grid (§4.1) and the two-box set (§6.2)
//! with the cell's own devices, fit both, and hand the models to the cell.

use vgr_hal::{Arm, Camera};

use super::Calibrations;
use super::config::CellConfig;
use super::error::CellError;
use super::geometry::part_top_height;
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

/// Measures [`MotionConfig::grasp_correction_mm`](super::MotionConfig) on a
/// part whose centre on the table is known (`part_xy`, world mm; e.g. a cup
/// placed on a fixture): from the arm's current pose (ideally the
/// calibration's reference pose, where the part is centred as in every
/// cycle), `frames` measurements of where the nominal camera model puts the
/// part are averaged, and the difference to the known place is returned in
/// the tool frame.
pub fn measure_grasp_correction<E: Camera, S: Camera, A: Arm>(
    rig: &mut Rig<E, S, A>,
    config: &CellConfig,
    part_xy: [f64; 2],
    frames: usize,
) -> Result<[f64; 2], CellError> {
    config.validate()?;
    if !(part_xy[0].is_finite() && part_xy[1].is_finite()) {
        return Err(CellError::config(
            "part_xy",
            format!("must be finite, got {part_xy:?}"),
        ));
    }
    let positioner = position::positioner(config, &Calibrations::default())?;
    let pose = rig.pose()?;
    let (mut sum, mut n) = ([0.0, 0.0], 0usize);
    for _ in 0..frames.max(1) {
        let Ok(state) = positioner.measure(rig)?.2 else {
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
        return Err(CellError::Geometry(
            "the calibration part was not measurable in any frame".into(),
        ));
    }
    let (ex, ey) = (sum[0] / n as f64, sum[1] / n as f64);
    let (sin, cos) = pose.theta.sin_cos();
    Ok([cos * ex + sin * ey, -sin * ex + cos * ey])
}
