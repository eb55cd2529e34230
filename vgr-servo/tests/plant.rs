//! The servo and positioner against a synthetic linear plant whose true
//! Jacobian is known, so every expected move can be computed independently.

use nalgebra::{Matrix4, Vector4};
use proptest::prelude::*;
use vgr_kinematics::{ComputedKinematics, ImageState, KinematicsError, WorldOffset, WorldPose};
use vgr_servo::{
    ConstantJacobian, Envelope, GainSchedule, Gains, HybridPositioner, KinematicsSource,
    Measurement, NextStep, PdServo, Phase, PositioningOutcome, ServoConfig, ServoError,
    SideDepthScaling, Strategy, THESIS_GAIN_SCALE,
};

const DESIRED: ImageState = ImageState::new(319.5, 239.5, 155.0, 0.0);
/// The pose at which the plant shows `DESIRED`.
const GOAL: WorldPose = WorldPose::new(10.0, -20.0, 200.0, 0.0);

/// The model Jacobian `∂s/∂pose`: −3 px/mm in u (moving the camera along +x
/// moves the target left), +3 px/mm in v, +1.5 px/mm in w (the gap grows as
/// the tool rises), and −1 for θ (turning the camera turns the image back).
fn model_j() -> Matrix4<f64> {
    Matrix4::new(
        -3.0, 0.0, 0.0, 0.0, //
        0.0, 3.0, 0.0, 0.0, //
        0.0, 0.0, 1.5, 0.0, //
        0.0, 0.0, 0.0, -1.0,
    )
}

/// A linear plant whose true Jacobian is `gain` times the model's.
struct Plant {
    j: Matrix4<f64>,
}

impl Plant {
    fn new(gain: f64) -> Self {
        Self {
            j: model_j() * gain,
        }
    }
    fn observe(&self, pose: &WorldPose) -> ImageState {
        let d = Vector4::from(*pose) - Vector4::from(GOAL);
        ImageState::from_vector(&(DESIRED.to_vector() + self.j * d))
    }
}

fn servo(gains: GainSchedule, config: ServoConfig) -> PdServo<ConstantJacobian> {
    let jacobian = ConstantJacobian::from_interaction(&model_j()).expect("regular");
    PdServo::new(jacobian, gains, config).expect("valid")
}

/// Runs a positioner on the plant from `start`; returns the outcome and the final pose.
fn run(
    positioner: &mut HybridPositioner<'_, ConstantJacobian>,
    plant: &Plant,
    start: WorldPose,
) -> (PositioningOutcome, WorldPose) {
    let mut pose = start;
    for _ in 0..100 {
        let observation = Measurement {
            pose,
            state: Some(plant.observe(&pose)),
            time_s: 0.0,
        };
        match positioner.step(observation).expect("valid step") {
            NextStep::Move { target, .. } => pose = target,
            NextStep::Finished(outcome) => return (outcome, pose),
        }
    }
    panic!("positioner never finished");
}

/// A computed-kinematics model that knows the true plant (an exact calibration).
struct Exact(Plant);

impl ComputedKinematics for Exact {
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError> {
        let inverse = self.0.j.try_inverse().expect("regular");
        Ok(WorldOffset::from_vector(
            &-(inverse * (s.to_vector() - DESIRED.to_vector())),
        ))
    }
}

/// A model that refuses every state as out of domain.
struct Refuses;

impl ComputedKinematics for Refuses {
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError> {
        Err(KinematicsError::OutOfDomain {
            axis: "u",
            value: s.u,
            min: 0.0,
            max: 1.0,
        })
    }
}

#[test]
fn coarse_step_is_minus_inverse_jacobian_times_high_gain_error() {
    let gains = GainSchedule::thesis();
    let mut s = servo(gains, ServoConfig::default());
    let measured = ImageState::new(DESIRED.u + 40.0, DESIRED.v - 30.0, DESIRED.w + 12.0, 0.0);
    let command = s.step(&measured, &DESIRED).expect("finite");
    assert_eq!(command.phase, Phase::Coarse);
    // −J⁻¹·(Kp·e): u: −(1/−3)·(0.64·40), v: −(1/3)·(0.8·−30), w: −(1/1.5)·(0.32·12).
    assert!((command.offset.dx - 0.64 * 40.0 / 3.0).abs() < 1e-9);
    assert!((command.offset.dy - 0.8 * 30.0 / 3.0).abs() < 1e-9);
    assert!((command.offset.dz + 0.32 * 12.0 / 1.5).abs() < 1e-9);
    assert_eq!(command.offset.dtheta, 0.0);
}

#[test]
fn derivative_term_acts_on_the_change_of_error() {
    let gains = GainSchedule::thesis();
    let mut s = servo(gains, ServoConfig::default());
    let first = ImageState::new(DESIRED.u + 40.0, DESIRED.v, DESIRED.w, 0.0);
    let second = ImageState::new(DESIRED.u + 30.0, DESIRED.v, DESIRED.w, 0.0);
    s.step(&first, &DESIRED).expect("finite");
    let command = s.step(&second, &DESIRED).expect("finite");
    let drive = gains.high.p[0] * 30.0 + gains.high.d[0] * (30.0 - 40.0);
    assert!((command.offset.dx - drive / 3.0).abs() < 1e-9);
}

#[test]
fn gains_switch_inside_the_fifteen_pixel_square() {
    let gains = GainSchedule::thesis();
    let config = ServoConfig::default();
    let cases = [
        (15.0, -15.0, Phase::Fine),
        (15.01, 0.0, Phase::Coarse),
        (0.0, -15.5, Phase::Coarse),
        (10.0, 10.0, Phase::Fine),
        (6.0, 0.0, Phase::Fine),
    ];
    for (eu, ev, expected) in cases {
        let mut s = servo(gains, config);
        let measured = ImageState::new(DESIRED.u + eu, DESIRED.v + ev, DESIRED.w + 40.0, 0.0);
        let command = s.step(&measured, &DESIRED).expect("finite");
        assert_eq!(command.phase, expected, "error ({eu}, {ev})");
        let set = if expected == Phase::Fine {
            gains.low
        } else {
            gains.high
        };
        assert!((command.offset.dx - set.p[0] * eu / 3.0).abs() < 1e-9);
        assert!((command.offset.dy + set.p[1] * ev / 3.0).abs() < 1e-9);
    }
}

#[test]
fn within_tolerance_commands_nothing() {
    let mut s = servo(GainSchedule::thesis(), ServoConfig::default());
    let measured = ImageState::new(DESIRED.u + 4.9, DESIRED.v - 5.0, DESIRED.w + 3.0, 1.0);
    let command = s.step(&measured, &DESIRED).expect("finite");
    assert!(command.converged);
    assert_eq!(command.phase, Phase::Converged);
    assert_eq!(command.offset, WorldOffset::default());
    // θ matters once it is controlled.
    let config = ServoConfig {
        control_theta: true,
        ..ServoConfig::default()
    };
    let mut s = servo(GainSchedule::thesis(), config);
    let command = s.step(&measured, &DESIRED).expect("finite");
    assert!(!command.converged);
    assert!(command.offset.dtheta != 0.0);
}

#[test]
fn steps_are_shortened_to_the_limit_along_their_direction() {
    let config = ServoConfig {
        max_step_mm: 10.0,
        ..ServoConfig::default()
    };
    let gains = GainSchedule::for_strategy(Strategy::VisualServo);
    let mut s = servo(gains, config);
    let measured = ImageState::new(DESIRED.u + 300.0, DESIRED.v + 300.0, DESIRED.w, 0.0);
    let command = s.step(&measured, &DESIRED).expect("finite");
    let o = command.offset;
    let length = (o.dx * o.dx + o.dy * o.dy + o.dz * o.dz).sqrt();
    assert!(command.limited);
    assert!((length - 10.0).abs() < 1e-9);
    assert!((o.dx + o.dy).abs() < 1e-9, "direction kept: {o:?}");
}

#[test]
fn nan_measurements_are_rejected() {
    let mut s = servo(GainSchedule::thesis(), ServoConfig::default());
    let bad = ImageState::new(f64::NAN, 1.0, 1.0, 0.0);
    assert!(matches!(
        s.step(&bad, &DESIRED),
        Err(ServoError::NotFinite {
            name: "measured u",
            ..
        })
    ));
    let bad_desired = ImageState::new(1.0, 1.0, f64::INFINITY, 0.0);
    assert!(matches!(
        s.step(&DESIRED, &bad_desired),
        Err(ServoError::NotFinite {
            name: "desired w",
            ..
        })
    ));
    let mut p = HybridPositioner::visual_servo(
        servo(GainSchedule::thesis(), ServoConfig::default()),
        DESIRED,
    );
    let result = p.step(Measurement {
        pose: GOAL,
        state: Some(bad),
        time_s: 0.0,
    });
    assert!(matches!(result, Err(ServoError::NotFinite { .. })));
    assert!(
        p.trace().records.is_empty(),
        "a rejected measurement is not recorded"
    );
}

#[test]
fn invalid_gains_and_config_are_refused() {
    let jacobian = ConstantJacobian::from_interaction(&model_j()).expect("regular");
    let unstable = GainSchedule {
        high: Gains::uniform(2.0, 0.5),
        ..GainSchedule::thesis()
    };
    assert!(PdServo::new(jacobian, unstable, ServoConfig::default()).is_err());
    let config = ServoConfig {
        tolerance_px: f64::NAN,
        ..ServoConfig::default()
    };
    assert!(PdServo::new(jacobian, GainSchedule::thesis(), config).is_err());
    assert!(ConstantJacobian::from_interaction(&Matrix4::zeros()).is_err());
}

#[test]
fn every_strategy_converges_on_a_mismatched_plant() {
    // The true plant is 15 % stronger than the model in every axis.
    let plant = Plant::new(1.15);
    let start = WorldPose::new(GOAL.x + 30.0, GOAL.y - 25.0, GOAL.z + 40.0, 0.0);
    for strategy in Strategy::ALL {
        let s = servo(GainSchedule::for_strategy(strategy), ServoConfig::default());
        let mut p = HybridPositioner::new(strategy, s, DESIRED)
            .with_kinematics(Exact(Plant::new(1.0)))
            .with_fallback(Exact(Plant::new(1.0)));
        let (outcome, pose) = run(&mut p, &plant, start);
        assert!(outcome.is_converged(), "{strategy}: {outcome}");
        let e = outcome.error().expect("converged has an error");
        assert!(e.max_abs_px() <= 5.0);
        // 5 px is under 2 mm on this plant.
        assert!((pose.x - GOAL.x).abs() < 2.0 && (pose.y - GOAL.y).abs() < 2.0);
        let trace = p.trace();
        assert_eq!(trace.records.len(), outcome.iterations() + 1);
        if strategy != Strategy::VisualServo {
            assert_eq!(trace.records[0].phase, Phase::LookAndMove);
        }
    }
}

#[test]
fn an_exact_calibration_needs_one_move() {
    let plant = Plant::new(1.0);
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::look_and_move(s, DESIRED, Exact(Plant::new(1.0)));
    let start = WorldPose::new(GOAL.x - 40.0, GOAL.y + 10.0, GOAL.z + 60.0, 0.0);
    let (outcome, pose) = run(&mut p, &plant, start);
    assert_eq!(outcome.iterations(), 1, "{outcome}");
    assert!((pose.x - GOAL.x).abs() < 1e-9 && (pose.z - GOAL.z).abs() < 1e-9);
}

#[test]
fn a_different_desired_state_is_reached_through_the_reference_correction() {
    // The calibration targets DESIRED; ask for w 30 px larger.
    let plant = Plant::new(1.0);
    let wanted = ImageState::new(DESIRED.u, DESIRED.v, DESIRED.w + 30.0, 0.0);
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::look_and_move(s, wanted, Exact(Plant::new(1.0)))
        .with_reference_state(DESIRED);
    let start = WorldPose::new(GOAL.x + 20.0, GOAL.y, GOAL.z, 0.0);
    let (outcome, pose) = run(&mut p, &plant, start);
    assert_eq!(outcome.iterations(), 1, "{outcome}");
    assert!(
        (pose.z - (GOAL.z + 20.0)).abs() < 1e-9,
        "30 px at 1.5 px/mm: {pose:?}"
    );
}

#[test]
fn side_depth_scaling_stretches_the_computed_height_change() {
    // A model that always asks for the same move: 20 mm along x, 30 mm down.
    struct Fixed;
    impl ComputedKinematics for Fixed {
        fn target_offset(&self, _: &ImageState) -> Result<WorldOffset, KinematicsError> {
            Ok(WorldOffset::new(20.0, 0.0, -30.0, 0.0))
        }
    }
    let scaling = SideDepthScaling {
        side_camera_x: -600.0,
        reference_target_x: 0.0,
        camera_offset: [40.0, 0.0],
    };
    // Goal tool x = 0 + 20, target under the camera at x = 60: 660 / 600.
    let pose = WorldPose::new(0.0, 0.0, 200.0, 0.0);
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::look_and_move(s, DESIRED, Fixed).with_side_depth_scaling(scaling);
    let decision = p
        .step(Measurement {
            pose,
            state: Some(ImageState::new(
                DESIRED.u + 50.0,
                DESIRED.v,
                DESIRED.w + 60.0,
                0.0,
            )),
            time_s: 0.0,
        })
        .expect("valid");
    let NextStep::Move { target, .. } = decision else {
        panic!("expected a move, got {decision:?}");
    };
    assert!((target.x - 20.0).abs() < 1e-12);
    assert!(
        (target.z - (200.0 - 30.0 * 660.0 / 600.0)).abs() < 1e-9,
        "{target:?}"
    );
    // Turned by 90°, the camera offset points along +y: the target x is the goal x.
    let turned = WorldPose::new(20.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
    assert!((scaling.factor(&turned) - 620.0 / 600.0).abs() < 1e-9);
    // Behind the side camera: no scaling.
    assert_eq!(scaling.factor(&WorldPose::new(-700.0, 0.0, 0.0, 0.0)), 1.0);
}

#[test]
fn neural_hybrid_falls_back_to_the_linear_model_out_of_domain() {
    let plant = Plant::new(1.0);
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::neural(s, DESIRED, Refuses, Exact(Plant::new(1.0)));
    let start = WorldPose::new(GOAL.x + 20.0, GOAL.y + 20.0, GOAL.z, 0.0);
    let (outcome, _) = run(&mut p, &plant, start);
    assert_eq!(outcome.iterations(), 1);
    assert_eq!(
        p.trace().records[0].source,
        Some(KinematicsSource::Fallback)
    );
    assert!(p.trace().used_fallback());
    // Without a fallback the refusal surfaces.
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::new(Strategy::NeuralHybrid, s, DESIRED).with_kinematics(Refuses);
    let result = p.step(Measurement {
        pose: start,
        state: Some(plant.observe(&start)),
        time_s: 0.0,
    });
    assert!(matches!(
        result,
        Err(ServoError::Kinematics(KinematicsError::OutOfDomain { .. }))
    ));
}

#[test]
fn a_hybrid_without_a_model_is_an_error() {
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::new(Strategy::LookAndMoveHybrid, s, DESIRED);
    let pose = WorldPose::new(GOAL.x + 20.0, GOAL.y, GOAL.z, 0.0);
    let result = p.step(Measurement {
        pose,
        state: Some(Plant::new(1.0).observe(&pose)),
        time_s: 0.0,
    });
    assert!(matches!(result, Err(ServoError::MissingKinematics(_))));
}

#[test]
fn a_lost_target_ends_the_run() {
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::visual_servo(s, DESIRED);
    let decision = p
        .step(Measurement {
            pose: GOAL,
            state: None,
            time_s: 0.5,
        })
        .expect("valid");
    assert_eq!(
        decision,
        NextStep::Finished(PositioningOutcome::TargetLost { iterations: 0 })
    );
    assert!(matches!(
        p.step(Measurement {
            pose: GOAL,
            state: None,
            time_s: 0.5
        }),
        Err(ServoError::Finished)
    ));
}

#[test]
fn a_command_outside_the_envelope_is_not_issued() {
    let plant = Plant::new(1.0);
    let config = ServoConfig {
        envelope: Envelope {
            min: WorldPose::new(-100.0, -100.0, 190.0, -1.0),
            max: WorldPose::new(100.0, 100.0, 400.0, 1.0),
        },
        ..ServoConfig::default()
    };
    // The goal is at z = 200; start at z 230 and ask for 45 px less w: z 200 − 30 = 170 < 190.
    let wanted = ImageState::new(DESIRED.u, DESIRED.v, DESIRED.w - 45.0, 0.0);
    let s = servo(GainSchedule::for_strategy(Strategy::VisualServo), config);
    let mut p = HybridPositioner::visual_servo(s, wanted);
    let mut pose = WorldPose::new(GOAL.x, GOAL.y, GOAL.z + 30.0, 0.0);
    let mut moves = Vec::new();
    let outcome = loop {
        let decision = p
            .step(Measurement {
                pose,
                state: Some(plant.observe(&pose)),
                time_s: 0.0,
            })
            .expect("valid");
        match decision {
            NextStep::Move { target, .. } => {
                assert!(config.envelope.contains(&target));
                moves.push(target);
                pose = target;
            }
            NextStep::Finished(outcome) => break outcome,
        }
    };
    let PositioningOutcome::Unsafe { rejected, .. } = outcome else {
        panic!("expected Unsafe, got {outcome}");
    };
    assert!(rejected.z < 190.0);
    assert!(moves.iter().all(|m| m.z >= 190.0));
}

#[test]
fn a_wrong_sign_model_is_caught_diverging() {
    // The true plant moves the image the other way: every step makes it worse.
    let plant = Plant::new(-1.0);
    let s = servo(GainSchedule::thesis(), ServoConfig::default());
    let mut p = HybridPositioner::visual_servo(s, DESIRED);
    let start = WorldPose::new(GOAL.x + 5.0, GOAL.y + 5.0, GOAL.z, 0.0);
    let (outcome, _) = run(&mut p, &plant, start);
    assert!(
        matches!(outcome, PositioningOutcome::Diverging { .. }),
        "{outcome}"
    );
    assert_eq!(outcome.iterations(), 3);
}

#[test]
fn the_iteration_limit_ends_the_run_not_converged() {
    let plant = Plant::new(1.0);
    let config = ServoConfig {
        max_iterations: 2,
        ..ServoConfig::default()
    };
    let slow = GainSchedule {
        high: Gains::uniform(0.2, 0.0),
        low: Gains::uniform(0.2, 0.0),
        switch_px: 15.0,
    };
    let mut p = HybridPositioner::visual_servo(servo(slow, config), DESIRED);
    let start = WorldPose::new(GOAL.x + 30.0, GOAL.y, GOAL.z, 0.0);
    let (outcome, _) = run(&mut p, &plant, start);
    let PositioningOutcome::NotConverged { iterations, error } = outcome else {
        panic!("expected NotConverged, got {outcome}");
    };
    assert_eq!(iterations, 2);
    // 90 px × 0.8 × 0.8.
    assert!((error.u + 90.0 * 0.64).abs() < 1e-9, "{error:?}");
}

/// Replays the sweep that chose THESIS_GAIN_SCALE (see `vgr_servo::gains`):
/// the scaled Table 1 converges for plant-gain errors up to ±20 %, while
/// 0.10 does not.
#[test]
fn thesis_scale_is_stable_for_twenty_percent_plant_error_and_0_10_is_not() {
    let starts = [
        WorldPose::new(GOAL.x + 33.0, GOAL.y + 20.0, GOAL.z + 27.0, 0.0),
        WorldPose::new(GOAL.x - 10.0, GOAL.y + 7.0, GOAL.z + 7.0, 0.0),
        WorldPose::new(GOAL.x + 50.0, GOAL.y - 33.0, GOAL.z - 53.0, 0.0),
    ];
    let converges = |scale: f64, gain: f64| {
        let schedule = GainSchedule {
            high: vgr_servo::gains::TABLE1_HIGH.scaled(scale),
            low: vgr_servo::gains::TABLE1_LOW.scaled(scale),
            switch_px: 15.0,
        };
        let config = ServoConfig {
            max_iterations: 40,
            max_step_mm: 1000.0,
            diverging_after: 40,
            envelope: Envelope {
                min: WorldPose::new(-1e4, -1e4, -1e4, -4.0),
                max: WorldPose::new(1e4, 1e4, 1e4, 4.0),
            },
            ..ServoConfig::default()
        };
        starts.iter().all(|&start| {
            let mut p = HybridPositioner::visual_servo(servo(schedule, config), DESIRED);
            run(&mut p, &Plant::new(gain), start).0.is_converged()
        })
    };
    for gain in [0.8, 0.9, 1.0, 1.1, 1.2] {
        assert!(converges(THESIS_GAIN_SCALE, gain), "plant gain {gain}");
    }
    assert!(
        !converges(0.10, 1.2),
        "0.10 should not converge at plant gain 1.2"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn step_never_panics_and_bounds_the_step(
        u in prop::num::f64::ANY, v in -1e6f64..1e6, w in -1e6f64..1e6, t in -10.0f64..10.0,
    ) {
        let config = ServoConfig { control_theta: true, ..ServoConfig::default() };
        let mut s = servo(GainSchedule::thesis(), config);
        match s.step(&ImageState::new(u, v, w, t), &DESIRED) {
            Ok(command) => {
                let o = command.offset;
                let length = (o.dx * o.dx + o.dy * o.dy + o.dz * o.dz).sqrt();
                prop_assert!(length <= config.max_step_mm + 1e-9);
                prop_assert!(o.dtheta.abs() <= config.max_step_rad + 1e-12);
                prop_assert!(command.error.theta.abs() <= std::f64::consts::FRAC_PI_2 + 1e-12);
            }
            Err(e) => prop_assert!(!u.is_finite(), "unexpected error {e}"),
        }
    }

    #[test]
    fn positioner_never_commands_outside_the_envelope(
        x in -400.0f64..400.0, y in -400.0f64..400.0, z in 0.0f64..600.0,
        strategy in prop::sample::select(Strategy::ALL.to_vec()),
    ) {
        let plant = Plant::new(1.1);
        let s = servo(GainSchedule::for_strategy(strategy), ServoConfig::default());
        let mut p = HybridPositioner::new(strategy, s, DESIRED)
            .with_kinematics(Exact(Plant::new(1.0)))
            .with_fallback(Exact(Plant::new(1.0)));
        let mut pose = WorldPose::new(x, y, z, 0.0);
        for _ in 0..60 {
            match p.step(Measurement { pose, state: Some(plant.observe(&pose)), time_s: 0.0 }) {
                Ok(NextStep::Move { target, .. }) => {
                    prop_assert!(Envelope::default().contains(&target));
                    pose = target;
                }
                Ok(NextStep::Finished(_)) => break,
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }
        prop_assert!(p.outcome().is_some());
    }
}
