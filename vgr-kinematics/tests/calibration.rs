//! Calibrations against samples made with a known camera model.

use std::sync::OnceLock;

use nalgebra::Point3;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vgr_kinematics::{
    CalibrationSample, ComputedKinematics, ImageState, KinematicsError, LinearCalibration,
    NeuralCalibration, NeuralConfig, PinholeCamera, SampleBox, SideCamera, TwoBoxWorkspace,
    WorldPose, point_image_state,
};

/// The calibration target's top centre, mm.
const TARGET: Point3<f64> = Point3::new(0.0, 0.0, 20.0);

/// An eye-in-hand camera with perspective, the default 40 mm mount offset,
/// and a misalignment: `yaw` about the optical axis plus a little tilt.
fn misaligned_camera(yaw: f64, tilt: f64) -> PinholeCamera {
    let mut camera = PinholeCamera::default();
    camera.mount.yaw = yaw;
    camera.mount.pitch = tilt;
    camera.mount.roll = -tilt;
    camera
}

/// The pose with the camera right above the target and the fingertips
/// 30 mm above its top.
fn base_pose(camera: &PinholeCamera) -> WorldPose {
    WorldPose::new(
        TARGET.x - camera.mount.offset[0],
        TARGET.y - camera.mount.offset[1],
        TARGET.z + 30.0,
        0.0,
    )
}

fn record(camera: &PinholeCamera, poses: &[WorldPose]) -> Vec<CalibrationSample> {
    let side = SideCamera::default();
    poses
        .iter()
        .map(|p| {
            let s = point_image_state(camera, &side, &TARGET, 0.0, p).expect("target visible");
            CalibrationSample::new(*p, s)
        })
        .collect()
}

fn desired(camera: &PinholeCamera) -> ImageState {
    point_image_state(
        camera,
        &SideCamera::default(),
        &TARGET,
        0.0,
        &base_pose(camera),
    )
    .expect("visible")
}

/// RMS position error (mm) of a calibration's offsets over held-out poses.
fn held_out_rms(k: &dyn ComputedKinematics, camera: &PinholeCamera, poses: &[WorldPose]) -> f64 {
    let base = base_pose(camera);
    let samples = record(camera, poses);
    let sse: f64 = samples
        .iter()
        .map(|s| {
            let o = k.target_offset(&s.state).expect("inside the domain");
            let truth = s.pose.offset_to(&base);
            (o.dx - truth.dx).powi(2) + (o.dy - truth.dy).powi(2) + (o.dz - truth.dz).powi(2)
        })
        .sum();
    (sse / samples.len() as f64).sqrt()
}

#[test]
fn linear_fit_recovers_slopes_and_angle() {
    let yaw = 2f64.to_radians();
    let camera = misaligned_camera(yaw, 0.0);
    let base = base_pose(&camera);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut poses = Vec::new();
    for i in -3..=3 {
        for j in -3..=3 {
            for k in -1..=1 {
                poses.push(WorldPose::new(
                    base.x + 5.0 * f64::from(i),
                    base.y + 5.0 * f64::from(j),
                    base.z + 100.0 + 10.0 * f64::from(k),
                    0.0,
                ));
            }
        }
    }
    // Sub-pixel measurement noise.
    let samples: Vec<CalibrationSample> = record(&camera, &poses)
        .into_iter()
        .map(|mut s| {
            s.state.u += rng.random_range(-0.3..0.3);
            s.state.v += rng.random_range(-0.3..0.3);
            s.state.w += rng.random_range(-0.3..0.3);
            s
        })
        .collect();
    let linear = LinearCalibration::fit(&samples, &desired(&camera)).expect("fits");
    // At the grid's mean height the camera is 250 mm above the target top.
    let depth = base.z + 100.0 + camera.mount.offset[2] - TARGET.z;
    let slope = camera.focal_px / depth;
    for (name, got) in [("x", linear.slope_x()), ("y", linear.slope_y())] {
        assert!(
            (got / slope - 1.0).abs() < 0.01,
            "slope {name}: {got} px/mm, expected {slope}"
        );
    }
    assert!(
        (linear.angle() - yaw).abs() < 0.2f64.to_radians(),
        "angle {}°",
        linear.angle().to_degrees()
    );
    // The z scale is the side camera's px/mm at the gripper's distance.
    let side = SideCamera::default();
    let expected = side.focal_px / (base.x - side.position[0]);
    let per_mm = linear.depth_polynomial().per_mm;
    assert!(
        (per_mm / expected - 1.0).abs() < 0.01,
        "z scale {per_mm} vs {expected}"
    );
}

/// On samples from an exactly linear world the fit is exact, and so are the
/// offsets it computes.
#[test]
fn linear_fit_is_exact_on_a_linear_world() {
    let (sx, sy, a) = (3.2, 2.9, -0.05f64);
    let (s, c) = a.sin_cos();
    let model = |x: f64, y: f64, z: f64| {
        let u = 310.0 - sx * c * x - sy * s * y + 0.1 * z;
        let v = 250.0 - sx * s * x + sy * c * y - 0.2 * z;
        let w = 12.0 + 1.4 * z - 0.089 * u + 6.0e-5 * u * u;
        ImageState::new(u, v, w, 0.4)
    };
    let mut samples = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            for k in 0..4 {
                let (x, y, z) = (
                    4.0 * f64::from(i) - 10.0,
                    3.0 * f64::from(j),
                    20.0 * f64::from(k) + 30.0,
                );
                samples.push(CalibrationSample::new(
                    WorldPose::new(x, y, z, 0.0),
                    model(x, y, z),
                ));
            }
        }
    }
    let desired = model(0.0, 0.0, 30.0);
    let linear = LinearCalibration::fit(&samples, &desired).expect("fits");
    assert!((linear.slope_x() - sx).abs() < 1e-9);
    assert!((linear.slope_y() - sy).abs() < 1e-9);
    assert!((linear.angle() - a).abs() < 1e-9);
    assert!((linear.depth_polynomial().quadratic - 6.0e-5).abs() < 1e-12);
    let o = linear
        .target_offset(&ImageState {
            theta: 0.9,
            ..model(7.0, -3.0, 80.0)
        })
        .expect("offset");
    assert!((o.dx + 7.0).abs() < 1e-7 && (o.dy - 3.0).abs() < 1e-7 && (o.dz + 50.0).abs() < 1e-7);
    assert!((o.dtheta - 0.5).abs() < 1e-12);
}

#[test]
fn degenerate_samples_are_refused() {
    let camera = PinholeCamera::default();
    let base = base_pose(&camera);
    let line: Vec<WorldPose> = (0..20)
        .map(|i| WorldPose::new(base.x + f64::from(i), base.y, base.z + 50.0, 0.0))
        .collect();
    let d = desired(&camera);
    assert!(matches!(
        LinearCalibration::fit(&record(&camera, &line), &d),
        Err(KinematicsError::Degenerate(_))
    ));
    let few = record(&camera, &line[..5]);
    assert!(matches!(
        LinearCalibration::fit(&few, &d),
        Err(KinematicsError::Degenerate(_))
    ));
    let mut nan = record(&camera, &line);
    nan[3].state.w = f64::NAN;
    assert!(matches!(
        LinearCalibration::fit(&nan, &d),
        Err(KinematicsError::Degenerate(_))
    ));
    assert!(matches!(
        NeuralCalibration::fit(&nan, &d, &NeuralConfig::default()),
        Err(KinematicsError::Degenerate(_))
    ));
}

/// The perspective camera and its calibrations on the thesis' plan, built
/// once for the tests below.
struct Trained {
    camera: PinholeCamera,
    linear: LinearCalibration,
    neural: NeuralCalibration,
}

fn trained() -> &'static Trained {
    static TRAINED: OnceLock<Trained> = OnceLock::new();
    TRAINED.get_or_init(|| {
        // Close to the part (60 mm above the fingertips) the perspective is
        // strong: the image scale changes 2.4× over the plan's height.
        let mut camera = misaligned_camera(2f64.to_radians(), 0.03);
        camera.mount.offset[2] = 60.0;
        let poses = TwoBoxWorkspace::default()
            .sample(&base_pose(&camera))
            .expect("plan");
        let samples = record(&camera, &poses);
        let d = desired(&camera);
        Trained {
            camera,
            linear: LinearCalibration::fit(&samples, &d).expect("linear fits"),
            neural: NeuralCalibration::fit(&samples, &d, &NeuralConfig::default())
                .expect("network trains"),
        }
    })
}

#[test]
fn neural_calibration_reaches_the_thesis_error_and_beats_linear() {
    let t = trained();
    let report = t.neural.report();
    assert!(report.converged, "final error {}", report.final_error);
    assert!(report.final_error <= 0.02);
    let held_out = TwoBoxWorkspace {
        upper: SampleBox {
            count: 200,
            ..TwoBoxWorkspace::default().upper
        },
        lower: SampleBox {
            count: 100,
            ..TwoBoxWorkspace::default().lower
        },
        seed: 99,
    }
    .sample(&base_pose(&t.camera))
    .expect("plan");
    // Keep the held-out states inside the training domain (a few near the
    // edges fall outside it and would be refused).
    let inside: Vec<WorldPose> = held_out
        .iter()
        .filter(|p| {
            t.neural
                .domain()
                .check(&record(&t.camera, &[**p])[0].state)
                .is_ok()
        })
        .copied()
        .collect();
    assert!(inside.len() > 250);
    let neural = held_out_rms(&t.neural, &t.camera, &inside);
    let linear = held_out_rms(&t.linear, &t.camera, &inside);
    assert!(
        neural < 0.75 * linear,
        "held-out RMS: neural {neural:.3} mm vs linear {linear:.3} mm"
    );
    // The desired state itself maps to no motion.
    let at_goal = t.neural.target_offset(t.neural.desired()).expect("inside");
    assert!(at_goal.dx.abs() < 1e-12 && at_goal.dz.abs() < 1e-12);
}

#[test]
fn neural_calibration_refuses_states_outside_its_domain() {
    let t = trained();
    let d = *t.neural.desired();
    let far = ImageState {
        u: d.u + 2000.0,
        ..d
    };
    assert!(matches!(
        t.neural.target_offset(&far),
        Err(KinematicsError::OutOfDomain { axis: "u", .. })
    ));
    let high = ImageState {
        w: t.neural.domain().w[1] + 1.0,
        ..d
    };
    assert!(matches!(
        t.neural.target_offset(&high),
        Err(KinematicsError::OutOfDomain { axis: "w", .. })
    ));
    // The linear calibration still answers there: the fallback.
    assert!(t.linear.target_offset(&far).is_ok());
}

#[test]
fn a_desired_state_outside_the_samples_is_refused() {
    let camera = PinholeCamera::default();
    let poses = TwoBoxWorkspace {
        upper: SampleBox {
            count: 20,
            ..TwoBoxWorkspace::default().upper
        },
        lower: SampleBox {
            count: 0,
            ..TwoBoxWorkspace::default().lower
        },
        seed: 1,
    }
    .sample(&base_pose(&camera))
    .expect("plan");
    let samples = record(&camera, &poses);
    // The upper box never comes down to the desired height.
    assert!(matches!(
        NeuralCalibration::fit(&samples, &desired(&camera), &NeuralConfig::default()),
        Err(KinematicsError::OutOfDomain { axis: "w", .. })
    ));
}

#[test]
fn two_box_plan_has_the_thesis_shape() {
    let base = WorldPose::new(10.0, -5.0, 40.0, 0.3);
    let plan = TwoBoxWorkspace::default();
    let poses = plan.sample(&base).expect("plan");
    assert_eq!(poses.len(), 3000);
    let inch = 25.4;
    let (upper, lower) = poses.split_at(2000);
    for p in upper {
        assert!((p.x - base.x).abs() <= inch && (p.y - base.y).abs() <= 0.75 * inch);
        assert!(p.z - base.z >= 2.0 * inch - 1e-9 && p.z - base.z <= 5.0 * inch + 1e-9);
        assert_eq!(p.theta, base.theta);
    }
    for p in lower {
        assert!((p.x - base.x).abs() <= 0.375 * inch && (p.y - base.y).abs() <= 0.375 * inch);
        assert!(p.z >= base.z && p.z - base.z <= 5.0 * inch + 1e-9);
    }
    // Uniform: the lower box's mean height is near its middle.
    let mean = lower.iter().map(|p| p.z - base.z).sum::<f64>() / 1000.0;
    assert!((mean - 2.5 * inch).abs() < 5.0, "mean {mean}");
    assert_eq!(plan.sample(&base).expect("plan"), poses);
    assert_ne!(
        TwoBoxWorkspace::with_seed(1).sample(&base).expect("plan"),
        poses
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any state: an offset or a typed error from both calibrations.
    #[test]
    fn offsets_never_panic(
        u in proptest::num::f64::ANY, v in -1e4..1e4f64,
        w in proptest::num::f64::ANY, theta in proptest::num::f64::ANY,
    ) {
        let t = trained();
        let s = ImageState::new(u, v, w, theta);
        for k in [&t.linear as &dyn ComputedKinematics, &t.neural] {
            if let Ok(o) = k.target_offset(&s) {
                prop_assert!(o.is_finite());
                prop_assert!(o.dtheta.abs() <= std::f64::consts::PI);
            }
        }
    }

    /// Any box geometry: poses inside the boxes or a typed error.
    #[test]
    fn plan_sampling_never_panics(
        size in proptest::array::uniform3(-10.0..200.0f64),
        count in 0usize..50,
        seed in any::<u64>(),
    ) {
        let b = SampleBox { size, center: [0.0, 0.0, 50.0], count };
        let plan = TwoBoxWorkspace { upper: b, lower: b, seed };
        match plan.sample(&WorldPose::default()) {
            Ok(poses) => {
                prop_assert_eq!(poses.len(), 2 * count);
                for p in poses {
                    prop_assert!((p.x).abs() <= 0.5 * size[0] && (p.z - 50.0).abs() <= 0.5 * size[2]);
                }
            }
            Err(e) => prop_assert!(size.iter().any(|&s| s < 0.0), "{e}"),
        }
    }
}

fn arbitrary_sample() -> impl Strategy<Value = CalibrationSample> {
    let value = prop_oneof![8 => -500.0..500.0f64, 1 => Just(f64::NAN), 1 => Just(0.0)];
    (
        proptest::array::uniform4(value.clone()),
        proptest::array::uniform4(value),
    )
        .prop_map(|(p, s)| {
            CalibrationSample::new(
                WorldPose::new(p[0], p[1], p[2], p[3]),
                ImageState::new(s[0], s[1], s[2], s[3]),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Arbitrary sample sets: a calibration or a typed error, never a panic.
    #[test]
    fn fits_never_panic(
        samples in proptest::collection::vec(arbitrary_sample(), 0..24),
        desired in proptest::array::uniform4(-500.0..500.0f64),
    ) {
        let desired = ImageState::new(desired[0], desired[1], desired[2], desired[3]);
        if let Ok(linear) = LinearCalibration::fit(&samples, &desired) {
            prop_assert!(linear.slope_x().is_finite() && linear.slope_y().is_finite());
        }
        let config = NeuralConfig {
            hidden: 4,
            train: vgr_kinematics::TrainConfig { max_epochs: 3, ..Default::default() },
            ..NeuralConfig::default()
        };
        if let Ok(neural) = NeuralCalibration::fit(&samples, &desired, &config) {
            prop_assert!(neural.domain().check(&desired).is_ok());
        }
    }

    /// Any tool pose: the state of a point target or a typed error.
    #[test]
    fn point_projection_never_panics(
        pose in proptest::array::uniform4(proptest::num::f64::ANY),
        angle in proptest::num::f64::ANY,
    ) {
        let camera = PinholeCamera::default();
        let side = SideCamera::default();
        let tool = WorldPose::new(pose[0], pose[1], pose[2], pose[3]);
        if let Ok(s) = point_image_state(&camera, &side, &TARGET, angle, &tool) {
            prop_assert!(s.theta.abs() <= std::f64::consts::PI);
        }
    }
}

/// A trained calibration saved as JSON and loaded back gives the same
/// offsets (to the last bits serde_json may round).
#[cfg(feature = "serde")]
#[test]
fn calibrations_survive_json() {
    let t = trained();
    let neural: NeuralCalibration =
        serde_json::from_str(&serde_json::to_string(&t.neural).expect("save")).expect("load");
    let linear: LinearCalibration =
        serde_json::from_str(&serde_json::to_string(&t.linear).expect("save")).expect("load");
    let s = ImageState {
        u: t.neural.desired().u + 15.0,
        w: t.neural.desired().w + 40.0,
        ..*t.neural.desired()
    };
    for (a, b) in [
        (t.neural.target_offset(&s), neural.target_offset(&s)),
        (t.linear.target_offset(&s), linear.target_offset(&s)),
    ] {
        let (a, b) = (
            a.expect("offset").to_vector(),
            b.expect("offset").to_vector(),
        );
        assert!((a - b).norm() < 1e-9, "{a} vs {b}");
    }
}
