//! Bad input never panics: typed errors, or a `None` grasp with reasons.

mod common;

use common::{check_grasp, shapes, shell};
use image::{GrayImage, Luma};
use proptest::prelude::*;
use vgr_grasp::{GraspError, Gripper, PlannerConfig, Rejection, plan_exhaustive, plan_grasp};
use vgr_vision::BoundaryImage;

fn gripper() -> Gripper {
    Gripper::new(5.0, 100.0, 10.0, 10.0)
}

#[test]
fn no_boundary_is_a_typed_error() {
    let config = PlannerConfig::default();
    for fill in [0u8, 255] {
        let img = BoundaryImage::from_encoded(GrayImage::from_pixel(50, 40, Luma([fill])));
        assert_eq!(
            plan_grasp(&img, (25.0, 20.0), &gripper(), &config),
            Err(GraspError::NoBoundary)
        );
        assert_eq!(
            plan_exhaustive(&img, (25.0, 20.0), &gripper(), &config),
            Err(GraspError::NoBoundary)
        );
    }
}

#[test]
fn tiny_images_are_refused() {
    let config = PlannerConfig::default();
    for (w, h) in [(1, 1), (0, 0), (2, 50), (50, 2)] {
        let img = BoundaryImage::from_encoded(GrayImage::from_pixel(w, h, Luma([128])));
        assert_eq!(
            plan_grasp(&img, (0.0, 0.0), &gripper(), &config),
            Err(GraspError::ImageTooSmall {
                width: w,
                height: h
            })
        );
    }
}

#[test]
fn bad_gripper_config_and_centroid_are_named() {
    let img = shell(&shapes::circle((100, 100), (50, 50), 20));
    let config = PlannerConfig::default();
    let inverted = Gripper::new(60.0, 40.0, 10.0, 10.0);
    assert!(matches!(
        plan_grasp(&img, (50.0, 50.0), &inverted, &config),
        Err(GraspError::InvalidGripper {
            field: "min_opening",
            ..
        })
    ));
    for (bad, field) in [
        (
            PlannerConfig {
                curvature_weight: f64::NAN,
                ..config
            },
            "curvature_weight",
        ),
        (
            PlannerConfig {
                center_weight: -1.0,
                ..config
            },
            "center_weight",
        ),
        (
            PlannerConfig {
                max_level: 0,
                ..config
            },
            "max_level",
        ),
    ] {
        match plan_grasp(&img, (50.0, 50.0), &gripper(), &bad) {
            Err(GraspError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    assert!(matches!(
        plan_grasp(&img, (f64::NAN, 50.0), &gripper(), &config),
        Err(GraspError::InvalidCentroid { .. })
    ));
}

#[test]
fn a_part_wider_than_the_gripper_everywhere_says_so() {
    let mask = shapes::circle((200, 200), (100, 100), 70);
    let img = shell(&mask);
    let narrow = Gripper::new(2.0, 60.0, 8.0, 8.0);
    for report in [
        plan_grasp(&img, (100.0, 100.0), &narrow, &PlannerConfig::default()),
        plan_exhaustive(&img, (100.0, 100.0), &narrow, &PlannerConfig::default()),
    ] {
        let report = report.expect("valid input");
        assert_eq!(report.grasp, None);
        assert!(report.ranked.is_empty());
        assert_eq!(report.rejections().dominant(), Some(Rejection::TooWide));
        assert_eq!(
            report.rejections().curvature + report.rejections().too_wide,
            report.candidates(),
            "{:?}",
            report.levels
        );
    }
    // Without early stop every level was tried.
    let report =
        plan_grasp(&img, (100.0, 100.0), &narrow, &PlannerConfig::default()).expect("valid");
    assert_eq!(report.levels.len(), 5);
}

#[test]
fn an_enormous_gripper_is_handled_quickly() {
    // Finger footprints far beyond the frame are clipped to it.
    let img = shell(&shapes::circle((120, 90), (60, 45), 30));
    let huge = Gripper::new(0.0, 16000.0, 16000.0, 16000.0);
    let report = plan_grasp(&img, (60.0, 45.0), &huge, &PlannerConfig::default()).expect("valid");
    let g = report.grasp.expect("a disc fits a huge jaw");
    assert!((g.width - 60.0).abs() <= 2.0);
}

/// A random part: a few overlapping ellipses and rectangles.
fn random_mask(size: (u32, u32), parts: &[(i32, i32, i32, i32, bool)]) -> GrayImage {
    shapes::blob(size, parts)
}

fn weight() -> impl Strategy<Value = f64> {
    prop_oneof![
        30 => 0.0f64..2.0,
        1 => Just(f64::NAN),
        1 => Just(-0.5),
        1 => Just(f64::INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_shapes_and_configs_never_panic_and_grasps_check_out(
        w in 3u32..160,
        h in 3u32..120,
        parts in prop::collection::vec((0i32..160, 0i32..120, 1i32..50, 1i32..40, any::<bool>()), 0..5),
        a in weight(), b in weight(), c in weight(),
        accept in prop_oneof![20 => 0.05f64..2.0, 1 => Just(0.0), 1 => Just(f64::NAN)],
        max_level in prop_oneof![20 => 1u8..=6, 1 => Just(0u8), 1 => Just(9u8)],
        early_stop in any::<bool>(),
        min_open in prop_oneof![20 => 0.0f64..40.0, 1 => Just(-1.0)],
        max_open in 1.0f64..150.0,
        finger in 0.5f64..30.0,
        tolerance in 0u32..20,
        cx in prop_oneof![0.0f64..160.0, Just(f64::NAN)],
    ) {
        let mask = random_mask((w, h), &parts);
        let img = shell(&mask);
        let gripper = Gripper::new(min_open, max_open, finger, finger);
        let config = PlannerConfig {
            curvature_weight: a,
            parallelism_weight: b,
            center_weight: c,
            accept_cost: accept,
            max_level,
            early_stop,
            collision_tolerance: tolerance,
            ..PlannerConfig::default()
        };
        for result in [
            plan_grasp(&img, (cx, 50.0), &gripper, &config),
            plan_exhaustive(&img, (cx, 50.0), &gripper, &config),
        ] {
            match result {
                Ok(report) => {
                    prop_assert!(gripper.validate().is_ok() && config.validate().is_ok());
                    for g in &report.ranked {
                        prop_assert!(g.cost <= config.accept_cost);
                        if let Err(e) = check_grasp(&img, g, &gripper, &config) {
                            prop_assert!(false, "{}: {:?}", e, g);
                        }
                    }
                    for l in &report.levels {
                        prop_assert!(l.candidates <= 2 * 4usize.pow(u32::from(l.level) + 1)
                            || l.level == config.max_level); // exhaustive: every pixel
                    }
                }
                Err(GraspError::InvalidGripper { .. }) => prop_assert!(gripper.validate().is_err()),
                Err(GraspError::InvalidConfig { .. }) => prop_assert!(config.validate().is_err()),
                Err(GraspError::InvalidCentroid { .. }) => prop_assert!(cx.is_nan()),
                Err(GraspError::NoBoundary) => prop_assert!(mask.pixels().all(|p| p[0] == 0)),
                Err(e) => prop_assert!(false, "unexpected {:?}", e),
            }
        }
    }

    #[test]
    fn the_same_input_gives_the_same_report(
        parts in prop::collection::vec((20i32..140, 20i32..100, 5i32..40, 5i32..30, any::<bool>()), 1..4),
    ) {
        let mask = random_mask((160, 120), &parts);
        let img = shell(&mask);
        let c = shapes::centroid(&mask);
        let g = Gripper::new(3.0, 60.0, 6.0, 6.0);
        let config = PlannerConfig::default();
        prop_assert_eq!(plan_grasp(&img, c, &g, &config), plan_grasp(&img, c, &g, &config));
    }
}
