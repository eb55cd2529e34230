//! Grasp rectangles and the Cornell metric against hand-computed geometry.

use std::f64::consts::FRAC_PI_4;

use approx::assert_abs_diff_eq;
use proptest::prelude::*;
use vgr_grasp::benchmark::{
    BenchmarkError, CornellCriterion, GraspRectangle, parse_cornell_rectangles,
};

fn rect(cx: f64, cy: f64, angle: f64, length: f64, height: f64) -> GraspRectangle {
    GraspRectangle::new((cx, cy), angle, length, height).expect("valid rectangle")
}

#[test]
fn jaccard_of_hand_computed_pairs() {
    let a = rect(0.0, 0.0, 0.0, 30.0, 10.0);
    assert_abs_diff_eq!(a.jaccard(&a), 1.0, epsilon = 1e-12);
    // Disjoint.
    assert_eq!(a.jaccard(&rect(100.0, 0.0, 0.0, 30.0, 10.0)), 0.0);
    // Turned 90°: a 10 × 10 overlap of two 300 px² rectangles: 100 / 500.
    assert_abs_diff_eq!(
        a.jaccard(&rect(0.0, 0.0, std::f64::consts::FRAC_PI_2, 30.0, 10.0)),
        0.2,
        epsilon = 1e-12
    );
    // One inside the other: 100 / 400.
    let big = rect(5.0, 5.0, 0.3, 20.0, 20.0);
    let small = rect(5.0, 5.0, 0.3, 10.0, 10.0);
    assert_abs_diff_eq!(big.jaccard(&small), 0.25, epsilon = 1e-12);
    // A square and itself turned 45°: the overlap is a regular octagon of
    // area s²·(2√2 − 2), so IoU = (2√2 − 2) / (2 − (2√2 − 2)) = √2 / 2.
    let square = rect(0.0, 0.0, 0.0, 2.0, 2.0);
    let turned = rect(0.0, 0.0, FRAC_PI_4, 2.0, 2.0);
    assert_abs_diff_eq!(
        square.jaccard(&turned),
        std::f64::consts::FRAC_1_SQRT_2,
        epsilon = 1e-12
    );
    // Half overlapping along the length: 15 × 10 of 300 + 300 − 150.
    assert_abs_diff_eq!(
        a.jaccard(&rect(15.0, 0.0, 0.0, 30.0, 10.0)),
        150.0 / 450.0,
        epsilon = 1e-12
    );
}

#[test]
fn corners_round_trip_and_angles_fold_modulo_pi() {
    let r = rect(40.0, 30.0, 0.4, 30.0, 12.0);
    let back = GraspRectangle::from_corners(r.corners()).expect("rectangle");
    assert_abs_diff_eq!(back.center.0, 40.0, epsilon = 1e-9);
    assert_abs_diff_eq!(back.center.1, 30.0, epsilon = 1e-9);
    assert_abs_diff_eq!(back.angle, 0.4, epsilon = 1e-12);
    assert_abs_diff_eq!(back.length, 30.0, epsilon = 1e-9);
    assert_abs_diff_eq!(back.height, 12.0, epsilon = 1e-9);
    // The same rectangle described from its other end.
    let flipped = rect(40.0, 30.0, 0.4 + std::f64::consts::PI, 30.0, 12.0);
    assert_abs_diff_eq!(flipped.angle, 0.4, epsilon = 1e-12);
    // 3 rad apart is π − 3 apart modulo π.
    assert_abs_diff_eq!(
        r.angle_difference(&rect(0.0, 0.0, 0.4 - 3.0, 1.0, 1.0)),
        std::f64::consts::PI - 3.0,
        epsilon = 1e-12
    );
}

#[test]
fn the_cornell_criterion_needs_both_angle_and_overlap() {
    let positive = rect(100.0, 100.0, 0.0, 30.0, 24.0);
    let criterion = CornellCriterion::default();
    assert!(criterion.is_correct(
        &rect(100.0, 100.0, 29f64.to_radians(), 30.0, 15.0),
        &[positive]
    ));
    // 31° off: wrong, however good the overlap.
    assert!(!criterion.is_correct(
        &rect(100.0, 100.0, 31f64.to_radians(), 30.0, 24.0),
        &[positive]
    ));
    // Right angle, but shifted 20 px along the length: IoU (30 − 20) / (30 + 20).
    let shifted = rect(120.0, 100.0, 0.0, 30.0, 24.0);
    assert_abs_diff_eq!(shifted.jaccard(&positive), 0.2, epsilon = 1e-12);
    assert!(!criterion.is_correct(&shifted, &[positive]));
    // Any positive will do.
    assert!(criterion.is_correct(&shifted, &[positive, shifted]));
    assert!(!criterion.is_correct(&positive, &[]));
}

#[test]
fn cornell_files_parse_and_skip_nan_rectangles() {
    let text = "253 319.7\n309 324\n307 350\n251 345.7\nNaN NaN\nNaN NaN\n1 2\n3 4\n\n";
    let rects = parse_cornell_rectangles(text).expect("parses");
    assert_eq!(rects.len(), 1);
    assert!(rects[0].length > rects[0].height);
    assert!(matches!(
        parse_cornell_rectangles("1 2\n3 x\n"),
        Err(BenchmarkError::BadLine { line: 2, .. })
    ));
    assert!(matches!(
        parse_cornell_rectangles("1 2 3\n"),
        Err(BenchmarkError::BadLine { line: 1, .. })
    ));
    assert_eq!(
        parse_cornell_rectangles("1 2\n3 4\n5 6\n"),
        Err(BenchmarkError::Incomplete { lines: 3 })
    );
    assert!(GraspRectangle::new((0.0, 0.0), f64::NAN, 1.0, 1.0).is_err());
    assert!(GraspRectangle::new((0.0, 0.0), 0.0, 0.0, 1.0).is_err());
}

proptest! {
    #[test]
    fn jaccard_is_symmetric_bounded_and_one_on_itself(
        a in (-50.0..50.0f64, -50.0..50.0f64, -4.0..4.0f64, 1.0..60.0f64, 1.0..60.0f64),
        b in (-50.0..50.0f64, -50.0..50.0f64, -4.0..4.0f64, 1.0..60.0f64, 1.0..60.0f64),
    ) {
        let ra = rect(a.0, a.1, a.2, a.3, a.4);
        let rb = rect(b.0, b.1, b.2, b.3, b.4);
        let (ab, ba) = (ra.jaccard(&rb), rb.jaccard(&ra));
        prop_assert!((0.0..=1.0).contains(&ab));
        prop_assert!((ab - ba).abs() < 1e-9);
        prop_assert!((ra.jaccard(&ra) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn any_text_parses_or_is_a_typed_error(text in ".{0,200}") {
        let _ = parse_cornell_rectangles(&text);
    }
}
