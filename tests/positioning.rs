//! The positioning loop on the simulated cell: convergence judged against
//! the simulator's ground truth, and every failure path with its typed outcome.

use image::GrayImage;
use vgr::cell::positioning::{Positioner, StateEstimator, VisionEstimator};
use vgr::cell::{Devices, Error};
use vgr::hal::{ErrorKind, WorldPose};
use vgr::kinematics::{ImageState, ServoGeometry};
use vgr::servo::{Envelope, Phase, PositioningOutcome, ServoConfig, ServoError, Strategy};
use vgr::sim::{Faults, LibraryPart, PartPose, SimArm, SimCamera, SimCell, SimConfig};
use vgr::vision::VisionError;

const CUP_HEIGHT: f64 = 58.0;
const DESIRED_W: f64 = 155.0;

fn cell_with_cup(seed: u64, at: (f64, f64), config: SimConfig) -> SimCell {
    let cell = SimCell::new(config, seed).expect("valid config");
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(at.0, at.1, 0.0))
        .expect("on the table");
    cell
}

fn rig(cell: &SimCell) -> Devices<SimCamera, SimCamera, SimArm, ()> {
    Devices::new(cell.eye_camera(), cell.side_camera(), cell.arm(), ())
}

fn positioner(strategy: Strategy) -> Positioner {
    Positioner::new(
        strategy,
        ServoGeometry::default(),
        VisionEstimator::default(),
    )
}

/// The tool pose that puts the nominal camera right above `at`, `gap` mm above
/// the cup top, plus an offset.
fn start_over(at: (f64, f64), gap: f64, dx: f64, dy: f64) -> WorldPose {
    WorldPose::new(at.0 - 40.0 + dx, at.1 + dy, CUP_HEIGHT + gap, 0.0)
}

#[test]
fn visual_servo_converges_onto_the_cup_from_known_starts() {
    let at = (15.0, -10.0);
    for (i, (dx, dy, gap)) in [
        (30.0, 20.0, 130.0),
        (-25.0, -15.0, 90.0),
        (10.0, -25.0, 160.0),
    ]
    .into_iter()
    .enumerate()
    {
        let cell = cell_with_cup(3 + i as u64, at, SimConfig::default());
        let mut rig = rig(&cell);
        rig.move_to(start_over(at, gap, dx, dy)).expect("reachable");
        let p = positioner(Strategy::VisualServo);
        let desired = p.default_desired(DESIRED_W);
        let run = p.run(&mut rig, &desired).expect("no hardware error");
        assert!(run.is_converged(), "start {i}: {}", run.outcome);
        let error = run.outcome.error().expect("converged");
        assert!(error.max_abs_px() <= 5.0);
        // Ground truth: the true optical centre is over the cup (5 px at
        // 223 mm depth is 1.4 mm; camera misalignment and tilt add a little)
        // and the fingertips are 155 px above its top in the side view: at the
        // side camera's 1.5 px/mm that is 103 mm, and the perspective of the
        // rim (its far edge is the topmost row) and of the fingers (nearer the
        // camera) stretch it to about 110 mm.
        let (centre, _) = cell.true_eye_camera_pose();
        let off = ((centre.x - at.0).powi(2) + (centre.y - at.1).powi(2)).sqrt();
        assert!(
            off < 4.0,
            "start {i}: optical centre {off:.2} mm off the cup"
        );
        let gap_mm = cell.true_arm_pose().z - CUP_HEIGHT;
        assert!((98.0..=118.0).contains(&gap_mm), "gap {gap_mm:.1} mm");
        assert!(run.iterations() <= 10, "{} iterations", run.iterations());
        assert_eq!(run.trace.records.len(), run.iterations() + 1);
    }
}

#[test]
fn the_gains_switch_inside_the_fifteen_pixel_square_on_the_cell() {
    let at = (10.0, 10.0);
    let cell = cell_with_cup(16, at, SimConfig::default());
    let mut rig = rig(&cell);
    rig.move_to(start_over(at, 170.0, 28.0, -20.0))
        .expect("reachable");
    let p = positioner(Strategy::VisualServo).with_gains(vgr::servo::GainSchedule::thesis());
    let run = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect("runs");
    assert!(run.is_converged(), "{}", run.outcome);
    let (mut coarse, mut fine) = (0, 0);
    for record in run.trace.records.iter().filter(|r| r.commanded.is_some()) {
        let e = record.error.expect("measured");
        let inside = e.u.abs() <= 15.0 && e.v.abs() <= 15.0;
        let expected = if inside { Phase::Fine } else { Phase::Coarse };
        assert_eq!(record.phase, expected, "error {e:?}");
        if inside {
            fine += 1;
        } else {
            coarse += 1;
        }
    }
    assert!(
        coarse > 0 && fine > 0,
        "both phases used: {coarse} coarse, {fine} fine"
    );
}

#[test]
fn theta_is_regulated_when_asked() {
    // The backing plate is a rectangle: its inertial axis defines θ.
    let cell = SimCell::new(SimConfig::default(), 17).expect("valid config");
    let part = LibraryPart::BackingPlate.part();
    let height = part.height();
    cell.place_part(part, PartPose::new(0.0, 0.0, 0.5))
        .expect("on the table");
    let mut rig = rig(&cell);
    rig.move_to(WorldPose::new(-30.0, 8.0, height + 160.0, 0.2))
        .expect("reachable");
    let config = ServoConfig {
        control_theta: true,
        ..ServoConfig::default()
    };
    let p = positioner(Strategy::VisualServo).with_config(config);
    // Desired: the plate's long axis along image u (θ = 0).
    let run = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect("runs");
    assert!(run.is_converged(), "{}", run.outcome);
    let e = run.outcome.error().expect("converged");
    assert!(e.theta.abs() <= config.tolerance_rad);
    // Ground truth: the camera heading (tool θ + mount yaw) now matches the
    // plate's axis modulo π.
    let truth = cell.true_arm_pose().theta + cell.true_eye_camera().mount.yaw;
    let folded = (truth - 0.5 + std::f64::consts::FRAC_PI_2).rem_euclid(std::f64::consts::PI)
        - std::f64::consts::FRAC_PI_2;
    assert!(folded.abs() < 0.06, "heading {truth:.3} vs plate 0.5");
}

#[test]
fn a_vanished_target_ends_the_run_target_lost() {
    let at = (0.0, 0.0);
    let config = SimConfig {
        faults: Faults {
            vanish_at_eye_capture: Some(3),
            ..Faults::default()
        },
        ..SimConfig::default()
    };
    let cell = cell_with_cup(11, at, config);
    let mut rig = rig(&cell);
    rig.move_to(start_over(at, 140.0, 30.0, 20.0))
        .expect("reachable");
    let p = positioner(Strategy::VisualServo);
    let run = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect("no hardware error");
    assert!(
        matches!(
            run.outcome,
            PositioningOutcome::TargetLost { iterations: 2 }
        ),
        "{}",
        run.outcome
    );
    assert!(run.lost_because.is_some(), "the vision error is kept");
    assert!(matches!(
        run.require_converged(),
        Err(Error::NotConverged(PositioningOutcome::TargetLost { .. }))
    ));
}

#[test]
fn a_command_beyond_the_envelope_is_unsafe_and_not_sent() {
    let at = (0.0, 0.0);
    let cell = cell_with_cup(12, at, SimConfig::default());
    let mut rig = rig(&cell);
    let start = start_over(at, 140.0, 0.0, 0.0);
    rig.move_to(start).expect("reachable");
    // The envelope forbids going lower than 5 mm below the start; the servo
    // must descend about 37 mm to reach w = 155 px.
    let config = ServoConfig {
        envelope: Envelope {
            min: WorldPose::new(-200.0, -200.0, start.z - 5.0, -3.2),
            max: WorldPose::new(200.0, 200.0, 320.0, 3.2),
        },
        ..ServoConfig::default()
    };
    let p = positioner(Strategy::VisualServo).with_config(config);
    let moves_before = cell.moves();
    let run = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect("no hardware error");
    let PositioningOutcome::Unsafe {
        rejected,
        iterations,
    } = run.outcome
    else {
        panic!("expected Unsafe, got {}", run.outcome);
    };
    assert!(rejected.z < start.z - 5.0);
    assert_eq!(
        cell.moves() - moves_before,
        iterations as u64,
        "refused move not sent"
    );
    assert!(cell.encoder_pose().z >= start.z - 5.0);
}

#[test]
fn an_arm_fault_mid_run_surfaces_with_its_kind() {
    let at = (0.0, 0.0);
    let config = SimConfig {
        faults: Faults {
            // Move 1 is the test's own start move; the run's second move faults.
            arm_fault_at_move: Some(3),
            ..Faults::default()
        },
        ..SimConfig::default()
    };
    let cell = cell_with_cup(13, at, config);
    let mut rig = rig(&cell);
    rig.move_to(start_over(at, 150.0, 30.0, 25.0))
        .expect("reachable");
    let p = positioner(Strategy::VisualServo);
    let error = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect_err("the arm faults");
    assert_eq!(
        error.hardware_kind(),
        Some((vgr::cell::Device::Arm, ErrorKind::Fault))
    );
    assert!(matches!(
        error,
        Error::Hardware {
            device: vgr::cell::Device::Arm,
            ..
        }
    ));
    assert!(std::error::Error::source(&error).is_some(), "cause kept");
}

#[test]
fn dropped_frames_are_retried() {
    let at = (0.0, 0.0);
    let mut config = SimConfig::default();
    config.faults.eye.dropped = vec![2, 3];
    let cell = cell_with_cup(14, at, config);
    let mut rig = rig(&cell);
    rig.move_to(start_over(at, 120.0, 20.0, 10.0))
        .expect("reachable");
    let p = positioner(Strategy::VisualServo);
    let run = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect("timeouts retried");
    assert!(run.is_converged(), "{}", run.outcome);
}

/// An estimator that reports NaN: a broken vision stage.
struct NanEstimator;

impl StateEstimator for NanEstimator {
    fn estimate(&self, _: &GrayImage, _: &GrayImage) -> Result<ImageState, VisionError> {
        Ok(ImageState::new(f64::NAN, 240.0, 155.0, 0.0))
    }
}

#[test]
fn nan_measurements_are_rejected() {
    let cell = cell_with_cup(15, (0.0, 0.0), SimConfig::default());
    let mut rig = rig(&cell);
    let p = Positioner::new(
        Strategy::VisualServo,
        ServoGeometry::default(),
        NanEstimator,
    );
    let moves_before = cell.moves();
    let error = p
        .run(&mut rig, &p.default_desired(DESIRED_W))
        .expect_err("NaN refused");
    assert!(
        matches!(error, Error::Servo(ServoError::NotFinite { .. })),
        "{error}"
    );
    assert_eq!(cell.moves(), moves_before, "nothing moved");
}

mod properties {
    use super::*;
    use proptest::prelude::*;
    use vgr::servo::Strategy;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        /// Any desired state: a typed error for a non-finite one, otherwise
        /// a run that ends with an outcome and never leaves the envelope.
        #[test]
        fn any_desired_state_gives_an_outcome_or_a_typed_error(
            u in prop_oneof![Just(f64::NAN), -500.0f64..1200.0],
            v in -500.0f64..1000.0,
            w in prop_oneof![Just(f64::INFINITY), -100.0f64..600.0],
            dx in -30.0f64..30.0,
        ) {
            let at = (0.0, 0.0);
            let cell = cell_with_cup(40, at, SimConfig::default());
            let mut rig = rig(&cell);
            rig.move_to(start_over(at, 140.0, dx, 0.0)).expect("reachable");
            let p = positioner(Strategy::VisualServo).with_config(ServoConfig {
                max_iterations: 6,
                ..ServoConfig::default()
            });
            let desired = ImageState::new(u, v, w, 0.0);
            match p.run(&mut rig, &desired) {
                Ok(run) => {
                    prop_assert!(desired.is_finite());
                    prop_assert!(run.iterations() <= 6);
                    prop_assert!(p.config.envelope.contains(&cell.encoder_pose()));
                }
                Err(e) => prop_assert!(
                    !desired.is_finite() || matches!(e, Error::Servo(_)),
                    "unexpected error {e}"
                ),
            }
        }
    }
}
