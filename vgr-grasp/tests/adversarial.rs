//! Adversarial inputs: arbitrary encoded bytes, extreme (but valid) gripper
//! and config values. Never a panic, and every cost the report holds is a
//! number.

mod common;

use common::{shapes, shell};
use image::GrayImage;
use proptest::prelude::*;
use vgr_grasp::{Gripper, PlannerConfig, plan_exhaustive, plan_grasp};
use vgr_vision::BoundaryImage;

/// A zero weight on a feature whose scale is tiny (friction 5e-324: the
/// parallelism over atan μ is ∞) must drop the term, not make the cost
/// 0 · ∞ = NaN (the cost multiplies by the weight before dividing).
#[test]
fn a_zero_weight_drops_its_term_even_when_the_scale_is_tiny() {
    let mask = shapes::merged_ellipses((640, 480));
    let img = shell(&mask);
    let c = shapes::centroid(&mask);
    let gripper = Gripper::new(0.0, 200.0, 6.0, 6.0);
    for (parallelism_weight, friction, curvature_weight, max_curvature) in [
        (0.0, 5e-324, 1.0, 0.25),
        (0.0, f64::MIN_POSITIVE, 1.0, 0.25),
        (0.6, 0.5, 0.0, 5e-324),
    ] {
        let config = PlannerConfig {
            parallelism_weight,
            friction,
            curvature_weight,
            max_curvature,
            ..PlannerConfig::default()
        };
        for report in [
            plan_grasp(&img, c, &gripper, &config).expect("valid"),
            plan_exhaustive(&img, c, &gripper, &config).expect("valid"),
        ] {
            for s in &report.samples {
                assert!(s.cost.is_none_or(|c| !c.is_nan()), "{s:?} with {config:?}");
            }
            if let Some(g) = report.best {
                assert!(!g.cost.is_nan(), "{g:?} with {config:?}");
            }
        }
    }
}

fn extreme_positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.01f64..4.0,
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(1e-300),
        1 => Just(5e-324),
        1 => Just(f64::MAX),
        1 => Just(1e300),
    ]
}

fn extreme_weight() -> impl Strategy<Value = f64> {
    prop_oneof![3 => 0.0f64..2.0, 1 => Just(0.0), 1 => Just(f64::MAX), 1 => Just(5e-324)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn arbitrary_bytes_and_extreme_values_never_panic(
        w in 3u32..48,
        h in 3u32..48,
        bytes in prop::collection::vec(any::<u8>(), 48 * 48),
        a in extreme_weight(), b in extreme_weight(), c in extreme_weight(),
        accept in extreme_positive(),
        max_curvature in extreme_positive(),
        friction in extreme_positive(),
        max_level in 1u8..=8,
        early_stop in any::<bool>(),
        max_open in prop_oneof![1.0f64..60.0, Just(16384.0)],
        finger in prop_oneof![1.0f64..20.0, Just(16384.0)],
        tolerance in prop_oneof![0u32..5, Just(u32::MAX)],
        max_ranked in prop_oneof![1usize..4, Just(vgr_grasp::MAX_RANKED)],
        cu in prop_oneof![0.0f64..48.0, Just(-1e300), Just(f64::MAX)],
    ) {
        let raw = bytes[..(w * h) as usize].to_vec();
        let img = BoundaryImage::from_encoded(GrayImage::from_raw(w, h, raw).expect("sized"));
        let gripper = Gripper::new(0.0, max_open, finger, finger);
        let config = PlannerConfig {
            curvature_weight: a,
            parallelism_weight: b,
            center_weight: c,
            accept_cost: accept,
            max_curvature,
            friction,
            max_level,
            early_stop,
            collision_tolerance: tolerance,
            max_ranked,
            ..PlannerConfig::default()
        };
        for result in [
            plan_grasp(&img, (cu, 10.0), &gripper, &config),
            plan_exhaustive(&img, (cu, 10.0), &gripper, &config),
        ] {
            let report = result.expect("valid input");
            for g in report.ranked.iter().chain(report.best.iter()).chain(report.grasp.iter()) {
                prop_assert!(!g.cost.is_nan(), "NaN cost {:?} with {:?}", g, config);
                prop_assert!(g.cost <= config.accept_cost || !report.ranked.contains(g));
            }
            for s in &report.samples {
                prop_assert!(s.cost.is_none_or(|c| !c.is_nan()), "NaN sample cost {:?}", s);
            }
            for l in &report.levels {
                prop_assert!(l.best_cost.is_none_or(|c| !c.is_nan()));
            }
        }
    }
}

/// Hand-built or deserialised counts (every field is public) add up
/// saturating instead of overflowing into a debug panic.
#[test]
fn rejection_totals_of_huge_counts_saturate() {
    use vgr_grasp::{LevelStats, PlanReport, Rejection, Rejections};
    let mut r = Rejections {
        curvature: usize::MAX,
        collision: 1,
        too_wide: usize::MAX,
        ..Rejections::default()
    };
    assert_eq!(r.total(), usize::MAX);
    assert_eq!(r.width(), usize::MAX);
    r.add(Rejection::Curvature);
    assert_eq!(r.curvature, usize::MAX);
    let level = LevelStats {
        level: 1,
        windows: 16,
        boundary_windows: 16,
        candidates: usize::MAX,
        rejections: r,
        best_cost: None,
        collision_checks: 0,
    };
    let report = PlanReport {
        grasp: None,
        ranked: Vec::new(),
        best: None,
        levels: vec![level, level],
        samples: Vec::new(),
        work_limited: false,
    };
    assert_eq!(report.candidates(), usize::MAX);
    assert_eq!(report.rejections().curvature, usize::MAX);
    assert_eq!(report.rejections().dominant(), Some(Rejection::Curvature));
}

/// A 4096×4096 frame with a part filling most of it, the deepest quadtree
/// and the largest gripper the validation allows: a report, no overflow.
#[test]
fn a_4096_frame_at_the_deepest_level_with_the_largest_gripper() {
    let mask = shapes::circle((4096, 4096), (2048, 2048), 1900);
    let img = shell(&mask);
    let config = PlannerConfig {
        max_level: vgr_grasp::MAX_LEVEL,
        early_stop: false,
        record_samples: false,
        ..PlannerConfig::default()
    };
    let m = vgr_grasp::MAX_GRIPPER_PX;
    let gripper = Gripper::new(0.0, m, 4.0, 4.0);
    let report = plan_grasp(&img, (2048.0, 2048.0), &gripper, &config).expect("valid input");
    assert_eq!(report.levels.len(), usize::from(vgr_grasp::MAX_LEVEL));
    let g = report.grasp.expect("a disc is graspable across");
    assert!((g.width - 3800.0).abs() < 4.0, "{g:?}");
    let wide = Gripper::new(0.0, m, m, m);
    let report = plan_grasp(&img, (2048.0, 2048.0), &wide, &PlannerConfig::default());
    assert!(report.is_ok());
}
