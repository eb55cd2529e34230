//! The calibration routine and the hybrids on the simulated cell: the
//! computed move lands near the target, the neural hybrid falls back to the
//! linear calibration out of its domain, and the hybrids need fewer
//! iterations than visual servoing with the same (Table 1) gains.

use std::sync::OnceLock;

use vgr::cell::positioning::{Positioner, VisionEstimator};
use vgr::cell::{CalibrationPlan, CalibrationReport, Devices, GridSpec, record_and_fit};
use vgr::hal::WorldPose;
use vgr::kinematics::{ComputedKinematics, KinematicsError, SampleBox, ServoGeometry};
use vgr::servo::{GainSchedule, KinematicsSource, Phase, ServoConfig, Strategy};
use vgr::sim::{LibraryPart, PartPose, SimArm, SimCamera, SimCell, SimConfig};

const DESIRED_W: f64 = 155.0;
const CUP_HEIGHT: f64 = 58.0;

fn base() -> Positioner {
    Positioner::new(
        Strategy::VisualServo,
        ServoGeometry::default(),
        VisionEstimator::default(),
    )
}

fn cell_with_cup(
    seed: u64,
    at: (f64, f64),
) -> (SimCell, Devices<SimCamera, SimCamera, SimArm, ()>) {
    let cell = SimCell::new(SimConfig::default(), seed).expect("valid config");
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(at.0, at.1, 0.0))
        .expect("on the table");
    let rig = Devices::new(cell.eye_camera(), cell.side_camera(), cell.arm(), ());
    (cell, rig)
}

/// A smaller plan than the thesis' (45 grid points, 300 two-box points) so
/// the test stays fast in debug builds.
fn calibration() -> &'static CalibrationReport {
    static CALIBRATION: OnceLock<CalibrationReport> = OnceLock::new();
    CALIBRATION.get_or_init(|| {
        let (_cell, mut rig) = cell_with_cup(21, (0.0, 0.0));
        rig.move_to(WorldPose::new(-30.0, -8.0, CUP_HEIGHT + 130.0, 0.0))
            .expect("reachable");
        let mut plan = CalibrationPlan {
            grid: GridSpec {
                points: [5, 3, 3],
                ..GridSpec::default()
            },
            ..CalibrationPlan::default()
        };
        plan.two_box.upper = SampleBox {
            count: 200,
            ..plan.two_box.upper
        };
        plan.two_box.lower = SampleBox {
            count: 100,
            ..plan.two_box.lower
        };
        let p = base();
        record_and_fit(&p, &mut rig, &p.default_desired(DESIRED_W), &plan)
            .expect("calibration succeeds on the default cell")
    })
}

/// The tool pose whose nominal camera is over `at`, `gap` mm above the cup
/// top, shifted by `(dx, dy)`.
fn start(at: (f64, f64), gap: f64, dx: f64, dy: f64) -> WorldPose {
    WorldPose::new(at.0 - 40.0 + dx, at.1 + dy, CUP_HEIGHT + gap, 0.0)
}

#[test]
fn the_routine_records_every_planned_pose_and_finds_the_reference() {
    let c = calibration();
    assert_eq!(
        c.linear_samples.len() + c.network_samples.len() + c.skipped,
        45 + 300
    );
    assert!(c.skipped < 20, "{} poses skipped", c.skipped);
    // The reference sees the desired state within the search tolerance.
    assert!((c.reference_state.u - c.desired.u).abs() < 1.5);
    assert!((c.reference_state.v - c.desired.v).abs() < 1.5);
    assert!((c.reference_state.w - c.desired.w).abs() < 1.5);
    // Both models send the reference state (nearly) nowhere.
    for model in [&*c.linear as &dyn ComputedKinematics, &*c.neural] {
        let o = model.target_offset(&c.reference_state).expect("in domain");
        assert!(
            o.dx.abs() < 2.0 && o.dy.abs() < 2.0 && o.dz.abs() < 2.0,
            "{o:?}"
        );
    }
}

#[test]
fn one_computed_move_lands_near_the_target() {
    let c = calibration();
    let at = (25.0, -15.0);
    for strategy in [Strategy::LookAndMoveHybrid, Strategy::NeuralHybrid] {
        let (_cell, mut rig) = cell_with_cup(22, at);
        rig.move_to(start(at, 180.0, 15.0, -10.0))
            .expect("reachable");
        let p = base()
            .with_strategy(strategy)
            .with_calibration(&c.calibration)
            .with_config(ServoConfig {
                max_iterations: 1,
                ..ServoConfig::default()
            });
        let run = p
            .run(&mut rig, &p.default_desired(DESIRED_W))
            .expect("runs");
        assert_eq!(run.trace.records[0].phase, Phase::LookAndMove);
        assert_eq!(run.trace.records[0].source, Some(KinematicsSource::Primary));
        let initial = run.trace.initial_rms().expect("measured");
        let after = run.trace.records[1].rms_px().expect("measured");
        assert!(
            initial > 40.0,
            "{strategy}: start too close ({initial:.1} px)"
        );
        assert!(after < 10.0, "{strategy}: {initial:.1} → {after:.1} px");
    }
}

#[test]
fn the_neural_hybrid_falls_back_to_the_linear_calibration_out_of_domain() {
    let c = calibration();
    let at = (-20.0, 10.0);
    let (_cell, mut rig) = cell_with_cup(23, at);
    // 45 mm to the side: far outside the network's 25 mm wide training box.
    let far = start(at, 170.0, 45.0, 30.0);
    rig.move_to(far).expect("reachable");
    let p = base()
        .with_strategy(Strategy::NeuralHybrid)
        .with_calibration(&c.calibration);
    let (_, _, state) = p.measure(&mut rig).expect("devices work");
    let state = state.expect("target in view");
    assert!(matches!(
        c.neural.target_offset(&state),
        Err(KinematicsError::OutOfDomain { .. })
    ));
    let run = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect("runs");
    assert_eq!(
        run.trace.records[0].source,
        Some(KinematicsSource::Fallback)
    );
    assert!(run.is_converged(), "{}", run.outcome);
}

#[test]
fn hybrids_need_fewer_iterations_than_visual_servoing() {
    let c = calibration();
    let starts = [
        ((10.0, 5.0), 170.0, 20.0, 15.0),
        ((-30.0, -20.0), 190.0, -18.0, 12.0),
    ];
    let mut totals = [0usize; 3];
    for (k, strategy) in Strategy::ALL.into_iter().enumerate() {
        for (i, &(at, gap, dx, dy)) in starts.iter().enumerate() {
            let (_cell, mut rig) = cell_with_cup(30 + i as u64, at);
            rig.move_to(start(at, gap, dx, dy)).expect("reachable");
            let p = base()
                .with_strategy(strategy)
                .with_calibration(&c.calibration)
                .with_gains(GainSchedule::thesis());
            let run = p
                .run(&mut rig, &p.default_desired(DESIRED_W))
                .expect("runs");
            assert!(run.is_converged(), "{strategy} start {i}: {}", run.outcome);
            totals[k] += run.iterations();
        }
    }
    assert!(
        totals[1] < totals[0] && totals[2] < totals[0],
        "iterations {totals:?}"
    );
}
