//! Planning among neighbours: no returned grasp's fingers touch them, as
//! checked here by geometry independent of the planner's sampling.

use image::{GrayImage, Luma};
use proptest::prelude::*;
use vgr_grasp::{
    Grasp, GraspError, Gripper, Obstacles, PlanReport, PlannerConfig, Rejection, plan_grasp,
    plan_grasp_among,
};
use vgr_vision::{BoundaryImage, encode_orientation};

const SIZE: u32 = 120;

/// A `side`-px square part centred in the image, with its edge normals.
fn square(side: u32) -> (BoundaryImage, (f64, f64)) {
    let (lo, hi) = (SIZE / 2 - side / 2, SIZE / 2 - side / 2 + side - 1);
    let mut img = GrayImage::new(SIZE, SIZE);
    for y in lo..=hi {
        for x in lo..=hi {
            let g = if y == lo || y == hi {
                encode_orientation(std::f32::consts::FRAC_PI_2)
            } else if x == lo || x == hi {
                encode_orientation(0.0)
            } else {
                255
            };
            img.put_pixel(x, y, Luma([g]));
        }
    }
    let c = f64::from(lo + hi) / 2.0;
    (BoundaryImage::from_encoded(img), (c, c))
}

fn mask(rects: &[(u32, u32, u32, u32)]) -> GrayImage {
    let mut m = GrayImage::new(SIZE, SIZE);
    for &(x0, y0, w, h) in rects {
        for y in y0..(y0 + h).min(SIZE) {
            for x in x0..(x0 + w).min(SIZE) {
                m.put_pixel(x, y, Luma([255]));
            }
        }
    }
    m
}

fn gripper() -> Gripper {
    Gripper::new(5.0, 44.0, 8.0, 6.0)
}

/// The neighbour pixels inside either finger's path of `g`: in grasp-axis
/// coordinates, `|t| <= F/2` and `w/2 < |s| <= opening/2 + D`.
fn neighbour_pixels_in_path(g: &Grasp, gripper: &Gripper, neighbours: &GrayImage) -> usize {
    let (dx, dy) = (g.p2.0 - g.p1.0, g.p2.1 - g.p1.1);
    let len = dx.hypot(dy);
    let (ax, ay) = (dx / len, dy / len);
    let opening = if g.opening > 0.0 {
        g.opening
    } else {
        gripper.max_opening
    };
    let reach = opening / 2.0 + gripper.finger_depth;
    neighbours
        .enumerate_pixels()
        .filter(|(_, _, p)| p[0] != 0)
        .filter(|&(x, y, _)| {
            let (rx, ry) = (f64::from(x) - g.center.0, f64::from(y) - g.center.1);
            let (s, t) = (rx * ax + ry * ay, -rx * ay + ry * ax);
            t.abs() <= gripper.finger_width / 2.0 && s.abs() > len / 2.0 && s.abs() <= reach
        })
        .count()
}

fn every_grasp(report: &PlanReport) -> Vec<Grasp> {
    report.grasp.iter().chain(&report.ranked).copied().collect()
}

#[test]
fn a_part_boxed_in_left_and_right_is_grasped_top_to_bottom() {
    let (image, c) = square(24);
    // Neighbours 8 px left and right of the part, taller than it.
    let neighbours = mask(&[(30, 40, 14, 40), (76, 40, 14, 40)]);
    let free = plan_grasp(&image, c, &gripper(), &PlannerConfig::default()).expect("valid");
    let among = plan_grasp_among(
        &image,
        c,
        &gripper(),
        &PlannerConfig::default(),
        &Obstacles::from_mask(&neighbours, 0),
    )
    .expect("valid");
    let grasp = among.grasp.expect("the vertical direction is free");
    assert!(
        (grasp.p1.0 - grasp.p2.0).abs() < 2.0,
        "closes along y: {grasp:?}"
    );
    for g in every_grasp(&among) {
        assert_eq!(
            neighbour_pixels_in_path(&g, &gripper(), &neighbours),
            0,
            "{g:?}"
        );
    }
    assert!(among.rejections().neighbour > 0);
    // The neighbours really are in the way of some grasp planned without them.
    assert!(
        every_grasp(&free)
            .iter()
            .any(|g| neighbour_pixels_in_path(g, &gripper(), &neighbours) > 0),
        "{free:?}"
    );
}

#[test]
fn a_part_boxed_in_on_all_sides_has_no_grasp_and_says_why() {
    let (image, c) = square(24);
    let neighbours = mask(&[
        (30, 30, 14, 60),
        (76, 30, 14, 60),
        (30, 30, 60, 14),
        (30, 76, 60, 14),
    ]);
    let report = plan_grasp_among(
        &image,
        c,
        &gripper(),
        &PlannerConfig::default(),
        &Obstacles::from_mask(&neighbours, 0),
    )
    .expect("valid");
    assert!(
        report.grasp.is_none() && report.ranked.is_empty(),
        "{:?}",
        report.grasp
    );
    assert_eq!(report.rejections().dominant(), Some(Rejection::Neighbour));
}

#[test]
fn no_obstacles_plan_exactly_as_without_them() {
    let (image, c) = square(30);
    let config = PlannerConfig::default();
    let free = plan_grasp(&image, c, &gripper(), &config).expect("valid");
    let among = plan_grasp_among(
        &image,
        c,
        &gripper(),
        &config,
        &Obstacles::from_mask(&mask(&[]), 3),
    )
    .expect("valid");
    assert_eq!(free, among);
}

#[test]
fn a_mask_of_another_size_is_a_typed_error() {
    let (image, c) = square(24);
    let obstacles = Obstacles::from_mask(&GrayImage::new(SIZE + 1, SIZE), 0);
    let err = plan_grasp_among(&image, c, &gripper(), &PlannerConfig::default(), &obstacles)
        .expect_err("sizes differ");
    assert!(matches!(err, GraspError::ObstacleSize { .. }), "{err}");
}

#[test]
fn the_clearance_grows_the_mask_by_a_square() {
    let o = Obstacles::from_mask(&mask(&[(50, 50, 1, 1)]), 3);
    assert_eq!(o.count(), 49);
    assert!(o.is_occupied(47, 53) && !o.is_occupied(46, 50) && !o.is_occupied(50, 54));
    assert!(!o.is_occupied(-1, 0) && !o.is_occupied(0, SIZE as i32));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Wherever the neighbours are, no grasp returned touches them, and the
    /// planner never panics.
    #[test]
    fn no_returned_grasp_touches_a_neighbour(
        rects in prop::collection::vec((0u32..SIZE, 0u32..SIZE, 1u32..30, 1u32..30), 0..6),
        side in 14u32..34,
        clearance in 0u32..4,
    ) {
        let (image, c) = square(side);
        let (lo, hi) = (SIZE / 2 - side / 2, SIZE / 2 - side / 2 + side - 1);
        // Neighbours do not overlap the part itself.
        let rects: Vec<_> = rects
            .into_iter()
            .filter(|&(x, y, w, h)| x + w <= lo || x > hi || y + h <= lo || y > hi)
            .collect();
        let neighbours = mask(&rects);
        let report = plan_grasp_among(&image, c, &gripper(), &PlannerConfig::default(), &Obstacles::from_mask(&neighbours, clearance)).expect("valid");
        for g in every_grasp(&report) {
            prop_assert_eq!(neighbour_pixels_in_path(&g, &gripper(), &neighbours), 0, "{:?}", g);
        }
    }
}

/// True when a pixel of `mask` lies under the body of grasp `g`: the
/// rectangle of `half` extents (along the grasp axis, across it), px,
/// centred on the grasp.
fn body_covers(g: &Grasp, mask: &GrayImage, half: [f64; 2]) -> bool {
    let (dx, dy) = (g.p2.0 - g.p1.0, g.p2.1 - g.p1.1);
    let len = dx.hypot(dy);
    let (ax, ay) = (dx / len, dy / len);
    mask.enumerate_pixels()
        .filter(|(_, _, p)| p[0] != 0)
        .any(|(x, y, _)| {
            let (rx, ry) = (f64::from(x) - g.center.0, f64::from(y) - g.center.1);
            (rx * ax + ry * ay).abs() <= half[0] && (-rx * ay + ry * ax).abs() <= half[1]
        })
}

/// With the body carried, a neighbour under the body's footprint but clear
/// of the fingers' path blocks the grasp too (for neighbours taller than the
/// body's underside); without it, it does not.
#[test]
fn a_neighbour_under_the_body_blocks_only_when_the_body_is_checked() {
    let (image, c) = square(24);
    // A post beside the part across the x axis, 12 px off it: clear of
    // 8 px fingers closing along x, inside a 40 px wide body.
    let neighbours = mask(&[(56, 74, 8, 4), (56, 42, 8, 4)]);
    let free = Obstacles::from_mask(&neighbours, 0);
    let config = PlannerConfig::default();
    let report = plan_grasp_among(&image, c, &gripper(), &config, &free).expect("valid");
    assert!(report.grasp.is_some());
    let with_body = Obstacles::from_mask(&neighbours, 0).with_body(30.0, 20.0);
    let report = plan_grasp_among(&image, c, &gripper(), &config, &with_body).expect("valid");
    for g in every_grasp(&report) {
        // Any grasp left keeps the body (30 × 20 px half extents) off the posts.
        assert!(!body_covers(&g, &neighbours, [30.0, 20.0]), "{g:?}");
    }
    assert!(report.rejections().neighbour > 0);
    assert_eq!(with_body.body(), Some([30.0, 20.0]));
    assert_eq!(
        Obstacles::from_mask(&neighbours, 0)
            .with_body(f64::NAN, 1.0)
            .body(),
        None
    );
}

/// The body may have its own obstacles: a post only the body could reach
/// (taller than its underside, but not one the fingers meet) blocks grasps
/// whose body covers it and no others, and the fingers' obstacles stay the
/// fingers'.
#[test]
fn the_body_checks_its_own_obstacles_and_the_fingers_theirs() {
    let (image, c) = square(24);
    let config = PlannerConfig::default();
    // Posts beside the part across the x axis, as above, in the body's mask
    // only: the fingers' mask is empty.
    let posts = mask(&[(56, 74, 8, 4), (56, 42, 8, 4)]);
    let body_only =
        Obstacles::from_mask(&GrayImage::new(SIZE, SIZE), 0).with_body_among(&posts, 30.0, 20.0);
    assert!(!body_only.is_occupied(58, 75));
    assert!(body_only.is_body_occupied(58, 75));
    let report = plan_grasp_among(&image, c, &gripper(), &config, &body_only).expect("valid");
    assert!(report.rejections().neighbour > 0);
    for g in every_grasp(&report) {
        assert!(!body_covers(&g, &posts, [30.0, 20.0]), "{g:?}");
    }
    // Neighbours low enough for the body to pass over (an empty body mask)
    // leave every grasp the plain planner finds, fingers permitting.
    let body_clear = Obstacles::from_mask(&GrayImage::new(SIZE, SIZE), 0).with_body_among(
        &GrayImage::new(SIZE, SIZE),
        30.0,
        20.0,
    );
    let among = plan_grasp_among(&image, c, &gripper(), &config, &body_clear).expect("valid");
    let plain = plan_grasp(&image, c, &gripper(), &config).expect("valid");
    assert_eq!(among.grasp, plain.grasp);
    assert_eq!(among.rejections().neighbour, 0);
}
