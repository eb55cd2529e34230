//! The grasp audit (`verify_grasp`) against grasps whose defects are known
//! by construction, every planner mode's grasps against the audit, the
//! exhaustive plan as the reference of every mode, and the work caps on the
//! extreme configurations that used to make a plan crawl.

mod common;

use common::{shapes, shell};
use image::{GrayImage, Luma};
use proptest::prelude::*;
use vgr_grasp::{
    CheckKind, Grasp, GraspError, Gripper, MAX_CANDIDATES, MAX_COLLISION_CHECKS, PlanReport,
    PlannerConfig, plan_exhaustive, plan_grasp, verify_grasp,
};

/// A hand-made grasp between two contacts.
fn grasp(p1: (f64, f64), p2: (f64, f64)) -> Grasp {
    common::grasp_between(p1, p2)
}

fn failed(mask: &GrayImage, g: &Grasp, gripper: &Gripper) -> Vec<CheckKind> {
    verify_grasp(g, mask, gripper, &PlannerConfig::default())
        .expect("valid input")
        .failures()
        .map(|c| c.kind)
        .collect()
}

/// A 20 px bar, x 40..=59, on a 100 × 100 frame.
fn bar() -> GrayImage {
    GrayImage::from_fn(100, 100, |x, y| {
        Luma([if (40..60).contains(&x) && (10..90).contains(&y) {
            255
        } else {
            0
        }])
    })
}

#[test]
fn a_grasp_straight_across_a_bar_passes_every_check() {
    let g = grasp((40.0, 50.0), (59.0, 50.0));
    assert!(failed(&bar(), &g, &Gripper::new(2.0, 40.0, 6.0, 6.0)).is_empty());
}

#[test]
fn each_known_defect_fails_its_own_check() {
    let mask = bar();
    let gripper = Gripper::new(2.0, 40.0, 6.0, 6.0);
    // 40° off the bar's normal: outside a μ = 0.5 cone (26.6° + tolerance
    // 8.6°) at both contacts.
    let oblique = grasp((40.0, 50.0), (59.0, 50.0 + 19.0 * 40f64.to_radians().tan()));
    let f = failed(&mask, &oblique, &gripper);
    assert!(f.contains(&CheckKind::FirstContactAntipodal), "{f:?}");
    assert!(f.contains(&CheckKind::SecondContactAntipodal), "{f:?}");
    // A contact in the interior, 6 px from the edge.
    let f = failed(&mask, &grasp((46.0, 50.0), (59.0, 50.0)), &gripper);
    assert!(f.contains(&CheckKind::FirstContactOnBoundary), "{f:?}");
    // Too wide for a 15 px jaw.
    let f = failed(
        &mask,
        &grasp((40.0, 50.0), (59.0, 50.0)),
        &Gripper::new(2.0, 15.0, 6.0, 6.0),
    );
    assert_eq!(f, [CheckKind::WidthAtMostMaximum]);
    // A block beside the bar where the open finger lands.
    let mut crowded = mask.clone();
    for y in 45..56 {
        for x in 66..72 {
            crowded.put_pixel(x, y, Luma([255]));
        }
    }
    let f = failed(&crowded, &grasp((40.0, 50.0), (59.0, 50.0)), &gripper);
    assert_eq!(f, [CheckKind::FingersFree]);
}

#[test]
fn a_contact_on_a_thin_wall_is_audited_on_the_wall_not_on_the_slit_behind_it() {
    // The polygon proptest drew crossing itself: a 1–2 px slit runs 2 px
    // behind the outline. The planner grasps the wall at (44, 114), whose
    // normal is 2° off the grasp line; the slit's tip, 3 px away across the
    // wall, has its normal 0.80 rad off and used to fail the grasp.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/slit_polygon.png");
    let mask = vgr_vision::fill_holes(&image::open(path).expect("test data").to_luma8());
    let gripper = Gripper::new(8.0, 20.0, 2.0, 2.0);
    let on_the_wall = grasp((44.0, 114.0), (51.0, 122.0));
    assert!(failed(&mask, &on_the_wall, &gripper).is_empty());
    let [_, (_, all), ..] = plans(&mask, shapes::centroid(&mask), &gripper);
    assert!(
        all.ranked
            .iter()
            .any(|g| g.p1 == on_the_wall.p1 && g.p2 == on_the_wall.p2)
    );
    for g in &all.ranked {
        assert!(failed(&mask, g, &gripper).is_empty(), "{g:?}");
    }
    // Tilted 40° about the wall's contact, the grasp still fails there.
    let (dx, dy) = (7.0f64, 8.0f64);
    let (s, c) = 40f64.to_radians().sin_cos();
    let tilted = grasp(
        (44.0, 114.0),
        (44.0 + dx * c - dy * s, 114.0 + dx * s + dy * c),
    );
    assert!(failed(&mask, &tilted, &gripper).contains(&CheckKind::FirstContactAntipodal));
}

#[test]
fn a_segment_across_a_gap_fails() {
    // A U: two prongs joined at the bottom; the grasp from the left prong's
    // outer edge to the right prong's outer edge crosses the gap.
    let u = GrayImage::from_fn(120, 100, |x, y| {
        let prong = (20..40).contains(&x) || (70..90).contains(&x);
        Luma([if (10..90).contains(&y) && (prong || y >= 70) {
            255
        } else {
            0
        }])
    });
    let f = failed(
        &u,
        &grasp((20.0, 30.0), (89.0, 30.0)),
        &Gripper::new(2.0, 80.0, 6.0, 4.0),
    );
    assert!(f.contains(&CheckKind::SegmentInside), "{f:?}");
}

#[test]
fn tip_to_tip_across_a_star_fails_at_the_vertices() {
    // An 8-point star: its tips are vertices whose normals span both edges.
    let (c, outer, inner) = ((100.0, 100.0), 80.0, 35.0);
    let vertices: Vec<(f64, f64)> = (0..16)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::PI / 8.0;
            let r = if k % 2 == 0 { outer } else { inner };
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect();
    let star = shapes::polygon((200, 200), &vertices);
    // The outermost part pixels of the tips on the x axis.
    let row = 100;
    let left = (0..200)
        .find(|&x| star.get_pixel(x, row)[0] != 0)
        .expect("left tip");
    let right = (0..200)
        .rev()
        .find(|&x| star.get_pixel(x, row)[0] != 0)
        .expect("right tip");
    let g = grasp((f64::from(left), 100.0), (f64::from(right), 100.0));
    let f = failed(&star, &g, &Gripper::new(2.0, 200.0, 4.0, 4.0));
    assert!(f.contains(&CheckKind::FirstContactAntipodal), "{f:?}");
    assert!(f.contains(&CheckKind::SecondContactAntipodal), "{f:?}");
    // And the planner refuses such contacts: no returned grasp ends on a tip.
    let img = shell(&star);
    let report = plan_exhaustive(
        &img,
        c,
        &Gripper::new(2.0, 200.0, 4.0, 4.0),
        &PlannerConfig::default(),
    )
    .expect("valid input");
    for g in &report.ranked {
        assert!(
            verify_grasp(
                g,
                &star,
                &Gripper::new(2.0, 200.0, 4.0, 4.0),
                &PlannerConfig::default()
            )
            .expect("valid")
            .passed()
        );
    }
}

#[test]
fn a_grasp_that_is_not_one_is_a_typed_error() {
    let g = grasp((f64::NAN, 1.0), (3.0, 4.0));
    assert!(matches!(
        verify_grasp(
            &g,
            &bar(),
            &Gripper::new(2.0, 40.0, 6.0, 6.0),
            &PlannerConfig::default()
        ),
        Err(GraspError::InvalidGrasp { .. })
    ));
    let g = grasp((40.0, 50.0), (59.0, 50.0));
    assert!(matches!(
        verify_grasp(
            &g,
            &bar(),
            &Gripper::new(2.0, f64::NAN, 6.0, 6.0),
            &PlannerConfig::default()
        ),
        Err(GraspError::InvalidGripper { .. })
    ));
}

/// Every mode, with the refinement on or off.
fn plans(mask: &GrayImage, c: (f64, f64), gripper: &Gripper) -> [(&'static str, PlanReport); 4] {
    let img = shell(mask);
    let base = PlannerConfig::default();
    let with = |early_stop, refine| PlannerConfig {
        early_stop,
        refine,
        ..base
    };
    let plan = |cfg: PlannerConfig| plan_grasp(&img, c, gripper, &cfg).expect("valid input");
    [
        ("early stop", plan(with(true, false))),
        ("all levels", plan(with(false, false))),
        ("refine", plan(with(true, true))),
        (
            "exhaustive",
            plan_exhaustive(&img, c, gripper, &base).expect("valid input"),
        ),
    ]
}

/// A star with `points` tips of radii `outer`/`inner`, turned by `turn`.
fn star(points: u32, outer: f64, inner: f64, turn: f64) -> GrayImage {
    let vertices: Vec<(f64, f64)> = (0..2 * points)
        .map(|k| {
            let a = turn + f64::from(k) * std::f64::consts::PI / f64::from(points);
            let r = if k % 2 == 0 { outer } else { inner };
            (80.0 + r * a.cos(), 80.0 + r * a.sin())
        })
        .collect();
    shapes::polygon((160, 160), &vertices)
}

/// Overlapping ellipses and rectangles.
fn blob(parts: &[(i32, i32, i32, i32, bool)]) -> GrayImage {
    shapes::blob((160, 120), parts)
}

/// The vertices in the order of their angle about their mean: a polygon
/// that does not cross itself. One that does leaves slits and slivers a
/// pixel or two wide, below what the audit's σ = 2 px normals resolve (the
/// planner and the audit then disagree about surfaces no finger can reach).
fn around_their_mean(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let n = v.len() as f64;
    let (mx, my) = v
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    v.sort_by(|a, b| {
        (a.1 - my)
            .atan2(a.0 - mx)
            .total_cmp(&(b.1 - my).atan2(b.0 - mx))
    });
    v
}

fn arb_shape() -> impl Strategy<Value = GrayImage> {
    prop_oneof![
        (3u32..10, 30.0f64..70.0, 0.3f64..0.9, 0.0f64..1.0)
            .prop_map(|(n, outer, ratio, turn)| star(n, outer, outer * ratio, turn)),
        prop::collection::vec(
            (20i32..140, 20i32..100, 4i32..40, 4i32..30, any::<bool>()),
            1..4
        )
        .prop_map(|parts| blob(&parts)),
        prop::collection::vec((10.0f64..150.0, 10.0f64..150.0), 3..8)
            .prop_map(|v| shapes::polygon((160, 160), &around_their_mean(v))),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// The audit passes every grasp any mode returns, the exhaustive plan is
    /// never beaten, the refinement reaches it, and it is never costlier
    /// than the early stop it starts from.
    #[test]
    fn every_mode_returns_audited_grasps_and_the_reference_is_never_beaten(
        mask in arb_shape(),
        opening in 20.0f64..120.0,
        finger in 2.0f64..12.0,
    ) {
        prop_assume!(mask.pixels().filter(|p| p[0] != 0).count() > 50);
        let c = shapes::centroid(&mask);
        // At least 8 px: the audit's normals (σ = 2 px) mean little on
        // thinner slivers.
        let gripper = Gripper::new(8.0, opening, finger, finger);
        let config = PlannerConfig::default();
        let [(_, early), (_, all), (_, refined), (_, reference)] = plans(&mask, c, &gripper);
        // The planner grasps the outer boundary (the boundary image fills
        // holes): audit against the same silhouette.
        let mask = vgr_vision::fill_holes(&mask);
        for (name, report) in [("early", &early), ("all", &all), ("refine", &refined), ("exhaustive", &reference)] {
            for g in &report.ranked {
                let audit = verify_grasp(g, &mask, &gripper, &config).expect("valid");
                prop_assert!(audit.passed(), "{}: {:?} {:?}", name, g, audit.failures().collect::<Vec<_>>());
            }
            if let Some(g) = &report.grasp {
                let best = reference.grasp.expect("the reference finds what any mode finds");
                prop_assert!(best.cost <= g.cost + 1e-12, "{} beat the reference", name);
            }
        }
        prop_assert_eq!(refined.grasp.map(|g| g.cost), reference.grasp.map(|g| g.cost));
        if let (Some(r), Some(e)) = (&refined.grasp, &early.grasp) {
            prop_assert!(r.cost <= e.cost);
        }
    }

    /// Any grasp values on any mask: a report or a typed error, never a panic.
    #[test]
    fn verify_grasp_takes_anything(
        w in 0u32..40, h in 0u32..40, fill in any::<u64>(),
        p in prop::array::uniform4(prop_oneof![-1e12f64..1e12, Just(f64::NAN), Just(f64::INFINITY), -50.0f64..50.0]),
        opening in prop_oneof![0.0f64..100.0, Just(16384.0)],
        finger in prop_oneof![1.0f64..40.0, Just(16384.0)],
    ) {
        let mut state = fill | 1;
        let mask = GrayImage::from_fn(w, h, |_, _| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            Luma([if state % 3 == 0 { 255 } else { 0 }])
        });
        let g = grasp((p[0], p[1]), (p[2], p[3]));
        let _ = verify_grasp(&g, &mask, &Gripper::new(0.0, opening, finger, finger), &PlannerConfig::default());
    }
}

fn work(report: &PlanReport) -> (usize, usize) {
    (
        report.levels.iter().map(|l| l.candidates).sum(),
        report.levels.iter().map(|l| l.collision_checks).sum(),
    )
}

#[test]
fn the_extreme_configurations_stay_within_the_work_caps() {
    // A 640 × 480 disc, 16 384 px fingers, eight levels, no early stop.
    let disc = shapes::circle((640, 480), (320, 240), 230);
    let img = shell(&disc);
    let huge = Gripper::new(1.0, 16384.0, 16384.0, 16384.0);
    for refine in [false, true] {
        let config = PlannerConfig {
            max_level: 8,
            early_stop: false,
            refine,
            record_samples: false,
            ..PlannerConfig::default()
        };
        let report = plan_grasp(&img, (320.0, 240.0), &huge, &config).expect("valid");
        let (candidates, checks) = work(&report);
        assert!(
            candidates <= MAX_CANDIDATES && checks <= MAX_COLLISION_CHECKS,
            "{candidates} {checks}"
        );
        assert!(report.grasp.is_some(), "a disc fits a huge jaw");
    }
    // Salt-and-pepper noise with every acceptance threshold out of the way.
    let mut state = 12345u64;
    let noise = GrayImage::from_fn(640, 480, |_, _| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        Luma([if state.is_multiple_of(2) { 255 } else { 0 }])
    });
    let img = vgr_vision::boundary_image(
        &noise,
        &vgr_vision::ShellParams {
            fill_holes: false,
            ..vgr_vision::ShellParams::default()
        },
    )
    .expect("valid mask");
    let config = PlannerConfig {
        max_level: 8,
        early_stop: false,
        refine: true,
        accept_cost: 1e300,
        max_curvature: 1e300,
        friction: 1e300,
        collision_tolerance: u32::MAX,
        max_ranked: vgr_grasp::MAX_RANKED,
        record_samples: false,
        ..PlannerConfig::default()
    };
    let report = plan_grasp(
        &img,
        (320.0, 240.0),
        &Gripper::new(0.0, 16384.0, 1.0, 1.0),
        &config,
    )
    .expect("valid");
    let (candidates, checks) = work(&report);
    assert!(
        candidates <= MAX_CANDIDATES && checks <= MAX_COLLISION_CHECKS,
        "{candidates} {checks}"
    );
    assert!(report.work_limited, "this plan reaches the cap and says so");
}
