//! The four object classes of thesis §8.2.2, drawn with known geometry.

mod common;

use common::shapes::{self, FRAME};
use common::{check_grasp, line_distance, shell};
use vgr_grasp::{Grasp, Gripper, PlanReport, PlannerConfig, plan_exhaustive, plan_grasp};

fn plan(
    mask: &image::GrayImage,
    gripper: &Gripper,
    config: &PlannerConfig,
) -> (vgr_vision::BoundaryImage, PlanReport) {
    let img = shell(mask);
    let report = plan_grasp(&img, shapes::centroid(mask), gripper, config).expect("valid input");
    for g in &report.ranked {
        check_grasp(&img, g, gripper, config).unwrap_or_else(|e| panic!("{e}: {g:?}"));
    }
    (img, report)
}

fn acceptable(report: &PlanReport) -> Grasp {
    let g = report
        .grasp
        .unwrap_or_else(|| panic!("no grasp: {:?}", report.levels));
    assert!(g.cost <= PlannerConfig::default().accept_cost);
    g
}

#[test]
fn square_grasp_joins_opposite_faces_near_the_centre() {
    let side = 120.0;
    let gripper = Gripper::new(5.0, 160.0, 16.0, 12.0);
    for angle in [0.0, 0.35] {
        let c = (300.0, 220.0);
        let mask = shapes::square(FRAME, c, side, angle);
        // Early stop at level 1 samples midlines side/8 off centre; two
        // levels bring the nearest to side/16.
        for config in [
            PlannerConfig::default(),
            PlannerConfig {
                early_stop: false,
                max_level: 2,
                ..PlannerConfig::default()
            },
        ] {
            let (_, report) = plan(&mask, &gripper, &config);
            let g = acceptable(&report);
            // Opposite faces: the line is along a face normal and as long as
            // the side.
            let rel = (g.angle - angle).rem_euclid(std::f64::consts::FRAC_PI_2);
            assert!(rel.min(std::f64::consts::FRAC_PI_2 - rel) < 0.05, "{g:?}");
            assert!((g.width - side).abs() < 3.0, "{g:?}");
            assert!(g.force_closure);
            let off = line_distance(&g, c);
            let bound = if config.early_stop {
                side / 8.0 + 1.5
            } else {
                0.1 * side
            };
            assert!(off <= bound, "off centre by {off} (bound {bound}): {g:?}");
        }
    }
}

#[test]
fn circle_grasp_is_radial() {
    let gripper = Gripper::new(5.0, 200.0, 16.0, 12.0);
    for r in [40, 90] {
        let mask = shapes::circle(FRAME, (330, 250), r);
        let (_, report) = plan(&mask, &gripper, &PlannerConfig::default());
        let g = acceptable(&report);
        assert!(line_distance(&g, (330.0, 250.0)) <= 3.0, "{g:?}");
        assert!((g.width - 2.0 * f64::from(r)).abs() <= 2.0, "{g:?}");
    }
}

#[test]
fn l_brace_is_grasped_the_short_way_without_collision() {
    let (long, thick) = (260.0, 70.0);
    let gripper = Gripper::new(5.0, 120.0, 20.0, 15.0);
    let mask = shapes::l_brace(FRAME, (200.0, 400.0), long, thick);
    let (_, report) = plan(&mask, &gripper, &PlannerConfig::default());
    let g = acceptable(&report);
    assert!((g.width - thick).abs() < 3.0, "{g:?}");
    // Either arm, across it: the line is axis-aligned.
    let a = g.angle.abs();
    assert!(
        a < 0.05 || (a - std::f64::consts::FRAC_PI_2).abs() < 0.05,
        "{g:?}"
    );
    // The long way exists and is refused as too wide once it is sampled.
    let forced = PlannerConfig {
        early_stop: false,
        ..PlannerConfig::default()
    };
    let (_, all) = plan(&mask, &gripper, &forced);
    assert!(all.rejections().too_wide > 0, "{:?}", all.levels);
    assert!((all.grasp.expect("graspable").width - thick).abs() < 3.0);
}

#[test]
fn concave_curved_and_polygonal_parts_get_an_acceptable_grasp() {
    for (name, mask, opening) in [
        ("merged_ellipses", shapes::merged_ellipses(FRAME), 130.0),
        ("complex_polygon", shapes::complex_polygon(FRAME), 150.0),
    ] {
        let gripper = Gripper::new(5.0, opening, 16.0, 12.0);
        let (_, report) = plan(&mask, &gripper, &PlannerConfig::default());
        let g = acceptable(&report);
        assert!(!report.ranked.is_empty(), "{name}");
        eprintln!(
            "{name}: level {} cost {:.3} {:?}",
            g.level,
            g.cost,
            report.rejections()
        );
    }
}

#[test]
fn ranked_grasps_are_sorted_distinct_and_all_valid() {
    let gripper = Gripper::new(5.0, 130.0, 16.0, 12.0);
    let mask = shapes::merged_ellipses(FRAME);
    let config = PlannerConfig {
        early_stop: false,
        ..PlannerConfig::default()
    };
    let (_, report) = plan(&mask, &gripper, &config);
    assert!(report.ranked.len() > 1, "{:?}", report.levels);
    assert_eq!(report.grasp, report.ranked.first().copied());
    assert_eq!(report.best, report.grasp);
    for w in report.ranked.windows(2) {
        assert!(w[0].cost <= w[1].cost);
        assert!(w[0].p1 != w[1].p1 || w[0].p2 != w[1].p2);
    }
}

#[test]
fn exhaustive_is_at_least_as_good_and_finds_the_square_centre() {
    let gripper = Gripper::new(5.0, 160.0, 16.0, 12.0);
    let c = (300.0, 220.0);
    let mask = shapes::square(FRAME, c, 120.0, 0.0);
    let img = shell(&mask);
    let config = PlannerConfig::default();
    let best = plan_exhaustive(&img, c, &gripper, &config).expect("valid");
    let g = best.grasp.expect("square is graspable");
    check_grasp(&img, &g, &gripper, &config).expect("valid grasp");
    assert!(line_distance(&g, c) <= 0.1 * 120.0, "{g:?}");
    let quick = plan_grasp(&img, c, &gripper, &config).expect("valid");
    assert!(g.cost <= quick.grasp.expect("graspable").cost + 1e-12);
}

#[test]
fn levels_respect_table_6_and_early_stop_stops() {
    let gripper = Gripper::new(5.0, 130.0, 16.0, 12.0);
    let mask = shapes::merged_ellipses(FRAME);
    let img = shell(&mask);
    let forced = PlannerConfig {
        early_stop: false,
        ..PlannerConfig::default()
    };
    let report = plan_grasp(&img, shapes::centroid(&mask), &gripper, &forced).expect("valid");
    assert_eq!(report.levels.len(), 5);
    for (i, l) in report.levels.iter().enumerate() {
        assert_eq!(usize::from(l.level), i + 1);
        assert!(
            l.candidates <= 2 * 4usize.pow(u32::from(l.level) + 1),
            "{l:?}"
        );
        assert!(l.boundary_windows <= l.windows);
        assert!(l.rejections.total() <= l.candidates);
    }
    assert_eq!(report.samples.len(), report.candidates());
    // With early stop the plan ends at the first level with an acceptable
    // grasp, and finds the same grasp the forced plan had at that level.
    let quick = plan_grasp(
        &img,
        shapes::centroid(&mask),
        &gripper,
        &PlannerConfig::default(),
    )
    .expect("valid");
    let stop = quick.final_level();
    assert!(quick.grasp.is_some());
    let first_ok = report
        .levels
        .iter()
        .find(|l| l.best_cost.is_some_and(|c| c <= 0.7))
        .expect("forced plan finds one");
    assert_eq!(stop, first_ok.level);
    assert_eq!(quick.levels[..], report.levels[..usize::from(stop)]);
}

#[test]
fn the_independent_check_catches_a_grasp_into_the_brace_corner() {
    // Across the horizontal arm right beside the vertical one: the upper
    // finger lands on the vertical arm.
    let (long, thick) = (260.0, 70.0);
    let gripper = Gripper::new(5.0, 120.0, 20.0, 15.0);
    let mask = shapes::l_brace(FRAME, (200.0, 400.0), long, thick);
    let img = shell(&mask);
    let config = PlannerConfig::default();
    let (x, top, bottom) = (200.0 + thick + 5.0, 400.0 - thick, 400.0);
    assert!(img.is_boundary(x as u32, top as u32) && img.is_boundary(x as u32, bottom as u32));
    let bad = common::grasp_between((x, bottom), (x, top));
    let err = check_grasp(&img, &bad, &gripper, &config).expect_err("fingers hit the arm");
    assert!(err.contains("under the fingers"), "{err}");
    // The same grasp far from the corner is fine.
    let x = 200.0 + long - 40.0;
    let good = Grasp {
        p1: (x, bottom),
        p2: (x, top),
        center: (x, (top + bottom) / 2.0),
        ..bad
    };
    check_grasp(&img, &good, &gripper, &config).expect("free grasp");
}

#[cfg(feature = "serde")]
#[test]
fn report_and_config_round_trip_through_json() {
    let gripper = Gripper::new(5.0, 130.0, 16.0, 12.0);
    let mask = shapes::merged_ellipses(FRAME);
    let (_, report) = plan(&mask, &gripper, &PlannerConfig::default());
    let json = serde_json::to_string(&report).expect("serialise");
    let back: PlanReport = serde_json::from_str(&json).expect("deserialise");
    // serde_json's default float parsing may miss the last bit.
    let (a, b) = (back.grasp.expect("grasp"), report.grasp.expect("grasp"));
    assert!((a.cost - b.cost).abs() < 1e-12 && a.p1 == b.p1 && a.p2 == b.p2);
    assert_eq!(back.ranked.len(), report.ranked.len());
    assert_eq!(back.samples.len(), report.samples.len());
    for (x, y) in back.levels.iter().zip(&report.levels) {
        assert_eq!(
            (x.level, x.candidates, x.rejections),
            (y.level, y.candidates, y.rejections)
        );
    }
    let config: PlannerConfig = serde_json::from_str(r#"{"accept_cost": 0.5}"#).expect("partial");
    assert_eq!(
        config,
        PlannerConfig {
            accept_cost: 0.5,
            ..PlannerConfig::default()
        }
    );
    let g: Gripper =
        serde_json::from_str(&serde_json::to_string(&gripper).expect("ser")).expect("de");
    assert_eq!(g, gripper);
}

#[test]
fn finger_footprints_lie_off_the_part_for_returned_grasps() {
    let gripper = Gripper::new(5.0, 120.0, 20.0, 15.0);
    let mask = shapes::l_brace(FRAME, (200.0, 400.0), 260.0, 70.0);
    let (img, report) = plan(&mask, &gripper, &PlannerConfig::default());
    let g = report.grasp.expect("graspable");
    for rect in g.finger_footprints(&gripper) {
        // Opposite corners are finger_depth × finger_width apart.
        let diag = ((rect[0].0 - rect[2].0).powi(2) + (rect[0].1 - rect[2].1).powi(2)).sqrt();
        assert!((diag - 15.0f64.hypot(20.0)).abs() < 1e-9);
        // The centre of each footprint is off the part.
        let cx = rect.iter().map(|p| p.0).sum::<f64>() / 4.0;
        let cy = rect.iter().map(|p| p.1).sum::<f64>() / 4.0;
        let on_image = cx >= 0.0 && cy >= 0.0;
        assert!(
            !on_image || !img.is_part(cx.round() as u32, cy.round() as u32),
            "{rect:?}"
        );
    }
}
