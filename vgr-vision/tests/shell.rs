//! Hole filling and the boundary image (§3.3, Fig. 4) against known geometry.

mod common;

use common::*;
use image::{GrayImage, Luma};
use proptest::prelude::*;
use std::f64::consts::PI;
use vgr_vision::{BoundaryImage, ShellParams, VisionError, boundary_image, fill_holes};

fn shell(mask: &GrayImage) -> BoundaryImage {
    boundary_image(mask, &ShellParams::default()).expect("valid mask")
}

fn boundary_pixels(b: &BoundaryImage) -> Vec<(u32, u32, f64)> {
    let mut out = Vec::new();
    for y in 0..b.height() {
        for x in 0..b.width() {
            if let Some(theta) = b.normal_at(x, y) {
                out.push((x, y, f64::from(theta)));
            }
        }
    }
    out
}

/// Every Bresenham line from an interior pixel to a point off the image meets
/// a boundary pixel before it reaches background or leaves the image.
fn assert_shell_closed(b: &BoundaryImage, step: usize) {
    let (w, h) = (i64::from(b.width()), i64::from(b.height()));
    let targets: Vec<(i64, i64)> = (0..48)
        .map(|k| {
            let t = k as f64 / 48.0 * 2.0 * PI;
            let r = (w + h) as f64 + 3.0;
            (
                (w as f64 / 2.0 + r * t.cos()) as i64,
                (h as f64 / 2.0 + r * t.sin()) as i64,
            )
        })
        .chain([(-1, -1), (w, -1), (-1, h), (w, h), (w / 2, -1), (-1, h / 3)])
        .collect();
    let mut interior = 0;
    for y in 0..b.height() {
        for x in 0..b.width() {
            if !b.is_interior(x, y) {
                continue;
            }
            interior += 1;
            if interior % step != 0 {
                continue;
            }
            for &(tx, ty) in &targets {
                let mut met = false;
                for (px, py) in bresenham(i64::from(x), i64::from(y), tx, ty) {
                    let inside = px >= 0 && py >= 0 && px < w && py < h;
                    if inside && b.is_boundary(px as u32, py as u32) {
                        met = true;
                        break;
                    }
                    assert!(
                        inside && b.is_interior(px as u32, py as u32),
                        "line ({x},{y})->({tx},{ty}) left the part at ({px},{py}) without a boundary pixel"
                    );
                }
                assert!(met);
            }
        }
    }
}

/// The classification matches the definition pixel by pixel: part pixels are
/// those of the hole-filled mask; boundary = part with a background (or
/// off-image) 8-neighbour; interior = the other part pixels.
fn assert_partition(mask: &GrayImage, b: &BoundaryImage) {
    let filled = fill_holes(mask);
    let (w, h) = (filled.width() as i64, filled.height() as i64);
    let part = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && filled.get_pixel(x as u32, y as u32)[0] != 0
    };
    for y in 0..h {
        for x in 0..w {
            let (ux, uy) = (x as u32, y as u32);
            if !part(x, y) {
                assert!(b.is_background(ux, uy), "({x},{y}) should be background");
                continue;
            }
            let edge = (-1..=1).any(|dy| (-1..=1).any(|dx| !part(x + dx, y + dy)));
            assert_eq!(b.is_boundary(ux, uy), edge, "boundary at ({x},{y})");
            assert_eq!(b.is_interior(ux, uy), !edge, "interior at ({x},{y})");
        }
    }
}

#[test]
fn disc_normals_are_radial() {
    let (cx, cy, r) = (100.3, 90.7, 40.0);
    let b = shell(&disc(200, 190, cx, cy, r));
    let pixels = boundary_pixels(&b);
    assert!(pixels.len() > 200);
    let mut worst: f64 = 0.0;
    let mut sum = 0.0;
    for &(x, y, theta) in &pixels {
        let radial = (f64::from(y) - cy).atan2(f64::from(x) - cx);
        let d = orientation_diff(theta, radial);
        worst = worst.max(d);
        sum += d;
    }
    let mean = sum / pixels.len() as f64;
    assert!(worst.to_degrees() < 4.5, "worst {}°", worst.to_degrees());
    assert!(mean.to_degrees() < 1.5, "mean {}°", mean.to_degrees());
    assert_shell_closed(&b, 7);
}

#[test]
fn rotated_square_normals_follow_the_sides() {
    let (cx, cy, half) = (80.0, 75.0, 40.0);
    for deg in [0.0f64, 5.0, 10.0, 25.0, 45.0, 70.0] {
        let a = deg.to_radians();
        let corners = regular_polygon(4, cx, cy, half * 2f64.sqrt(), a + PI / 4.0);
        let b = shell(&polygon(160, 150, &corners));
        let (mut checked, mut sum) = (0, 0.0);
        for (x, y, theta) in boundary_pixels(&b) {
            let (px, py) = (f64::from(x), f64::from(y));
            if corners
                .iter()
                .any(|&(qx, qy)| (px - qx).hypot(py - qy) < 6.0)
            {
                continue;
            }
            // The side nearest to the pixel: its normal is a + kπ/2.
            let (u, v) = (
                (px - cx) * a.cos() + (py - cy) * a.sin(),
                -(px - cx) * a.sin() + (py - cy) * a.cos(),
            );
            let normal = if u.abs() > v.abs() { a } else { a + PI / 2.0 };
            let d = orientation_diff(theta, normal).to_degrees();
            assert!(d < 4.5, "{deg}°: pixel ({x},{y}) normal off by {d}°");
            checked += 1;
            sum += d;
        }
        assert!(
            sum / f64::from(checked) < 2.5,
            "{deg}°: mean error {}°",
            sum / f64::from(checked)
        );
        assert!(checked > 200, "{deg}°: only {checked} side pixels");
        assert_shell_closed(&b, 11);
    }
}

#[test]
fn ring_is_filled_before_the_shell() {
    let outer = disc(120, 120, 60.0, 60.0, 40.0);
    let ring = minus(&outer, &disc(120, 120, 60.0, 60.0, 20.0));
    assert_eq!(fill_holes(&ring), outer);
    let b = shell(&ring);
    assert!(b.is_interior(60, 60), "the hole is interior after filling");
    assert_partition(&ring, &b);
    assert_shell_closed(&b, 5);

    let raw = boundary_image(
        &ring,
        &ShellParams {
            fill_holes: false,
            ..ShellParams::default()
        },
    )
    .unwrap();
    assert!(raw.is_background(60, 60));
    assert!(
        raw.is_boundary(60 + 21, 60),
        "the hole's edge is boundary when not filled"
    );
}

#[test]
fn fill_holes_uses_background_4_connectivity() {
    // A diamond closed only by diagonal steps: its centre is a hole.
    let mut diamond = GrayImage::new(9, 9);
    for (x, y) in [
        (4, 1),
        (5, 2),
        (6, 3),
        (7, 4),
        (6, 5),
        (5, 6),
        (4, 7),
        (3, 6),
        (2, 5),
        (1, 4),
        (2, 3),
        (3, 2),
    ] {
        diamond.put_pixel(x, y, Luma([1]));
    }
    let filled = fill_holes(&diamond);
    assert_eq!(
        count(&filled),
        12 + 13,
        "ring of 12 plus the 13 pixels inside"
    );
    assert_eq!(filled.get_pixel(4, 4)[0], 255);
    // A C shape open to the outside keeps its bay.
    let c = minus(
        &disc(40, 40, 20.0, 20.0, 15.0),
        &polygon(
            40,
            40,
            &[(15.0, 15.0), (40.0, 15.0), (40.0, 25.0), (15.0, 25.0)],
        ),
    );
    assert_eq!(fill_holes(&c), threshold_any(&c));
}

fn threshold_any(a: &GrayImage) -> GrayImage {
    GrayImage::from_fn(a.width(), a.height(), |x, y| {
        Luma([if a.get_pixel(x, y)[0] != 0 { 255 } else { 0 }])
    })
}

#[test]
fn shapes_touching_the_image_edge_get_a_boundary_there() {
    let all = GrayImage::from_pixel(30, 20, Luma([255]));
    let b = shell(&all);
    for y in 0..20 {
        for x in 0..30 {
            let edge = x == 0 || y == 0 || x == 29 || y == 19;
            assert_eq!(b.is_boundary(x, y), edge);
        }
    }
    // A disc cut by the left edge: the cut column is boundary with a horizontal normal.
    let b = shell(&disc(100, 100, 10.0, 50.0, 30.0));
    for y in 35..65 {
        let theta = f64::from(b.normal_at(0, y).expect("edge pixel is boundary"));
        assert!(
            orientation_diff(theta, 0.0).to_degrees() < 10.0,
            "row {y}: {}",
            theta.to_degrees()
        );
    }
    assert_shell_closed(&b, 3);
}

#[test]
fn degenerate_inputs() {
    assert!(matches!(
        boundary_image(&GrayImage::new(0, 5), &ShellParams::default()),
        Err(VisionError::EmptyImage {
            width: 0,
            height: 5
        })
    ));
    assert_eq!(fill_holes(&GrayImage::new(0, 0)).dimensions(), (0, 0));
    let one = GrayImage::from_pixel(1, 1, Luma([7]));
    assert!(shell(&one).is_boundary(0, 0));
    let black = GrayImage::new(50, 40);
    let b = shell(&black);
    assert!(b.as_image().pixels().all(|p| p[0] == 0));
    let too_smooth = ShellParams {
        smoothing_iterations: 33,
        ..ShellParams::default()
    };
    assert!(matches!(
        boundary_image(&one, &too_smooth),
        Err(VisionError::InvalidParameter { .. })
    ));
    // A lone pixel: zero gradient, orientation 0 by definition.
    let mut dot = GrayImage::new(9, 9);
    dot.put_pixel(4, 4, Luma([255]));
    let theta = shell(&dot).normal_at(4, 4).unwrap();
    assert!(f64::from(theta) < 0.01);
}

/// Random masks: a few discs and rectangles plus salt noise, some touching the edge.
fn arb_mask() -> impl Strategy<Value = GrayImage> {
    let shape = (0.0f64..48.0, 0.0f64..40.0, 1.0f64..14.0, any::<bool>());
    (
        1u32..48,
        1u32..40,
        prop::collection::vec(shape, 0..5),
        prop::collection::vec((0u32..48, 0u32..40), 0..12),
    )
        .prop_map(|(w, h, shapes, salt)| {
            let mut m = GrayImage::from_fn(w, h, |x, y| {
                let (px, py) = (f64::from(x), f64::from(y));
                let on = shapes.iter().any(|&(cx, cy, r, round)| {
                    if round {
                        (px - cx).hypot(py - cy) <= r
                    } else {
                        (px - cx).abs() <= r && (py - cy).abs() <= r / 2.0
                    }
                });
                Luma([if on { 200 } else { 0 }])
            });
            for (x, y) in salt {
                if x < w && y < h {
                    m.put_pixel(x, y, Luma([255 - m.get_pixel(x, y)[0]]));
                }
            }
            m
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn shell_is_closed_and_partition_matches_definition(mask in arb_mask(), iterations in 0u32..6) {
        let params = ShellParams { smoothing_iterations: iterations, fill_holes: true, normal_radius: iterations };
        let b = boundary_image(&mask, &params).unwrap();
        prop_assert_eq!(b.width(), mask.width());
        assert_partition(&mask, &b);
        assert_shell_closed(&b, 3);
    }

    #[test]
    fn fill_holes_is_a_closure(mask in arb_mask()) {
        let filled = fill_holes(&mask);
        // Superset, idempotent, and what it added is not reachable from the border.
        for (x, y, p) in mask.enumerate_pixels() {
            if p[0] != 0 { prop_assert_eq!(filled.get_pixel(x, y)[0], 255); }
        }
        prop_assert_eq!(&fill_holes(&filled), &filled);
        let bg_of_filled = invert(&filled);
        let reach = fill_holes(&invert(&bg_of_filled));
        prop_assert_eq!(reach, filled.clone());
        // Background of the result is exactly the border-reachable background of the input.
        let (w, h) = mask.dimensions();
        let mut seen = vec![false; (w * h) as usize];
        let mut stack: Vec<(u32, u32)> = Vec::new();
        for x in 0..w { stack.push((x, 0)); stack.push((x, h - 1)); }
        for y in 0..h { stack.push((0, y)); stack.push((w - 1, y)); }
        while let Some((x, y)) = stack.pop() {
            let i = (y * w + x) as usize;
            if seen[i] || mask.get_pixel(x, y)[0] != 0 { continue; }
            seen[i] = true;
            if x > 0 { stack.push((x - 1, y)); }
            if y > 0 { stack.push((x, y - 1)); }
            if x + 1 < w { stack.push((x + 1, y)); }
            if y + 1 < h { stack.push((x, y + 1)); }
        }
        for (x, y, p) in filled.enumerate_pixels() {
            prop_assert_eq!(p[0] == 0, seen[(y * w + x) as usize]);
        }
    }

    #[test]
    fn boundary_image_never_panics(w in 0u32..30, h in 0u32..30, fill in any::<u8>(), iterations in 0u32..40, radius in 0u32..20, holes in any::<bool>()) {
        let mask = GrayImage::from_pixel(w, h, Luma([fill]));
        let params = ShellParams { smoothing_iterations: iterations, fill_holes: holes, normal_radius: radius };
        match boundary_image(&mask, &params) {
            Ok(b) => prop_assert_eq!(b.as_image().dimensions(), (w, h)),
            Err(e) => prop_assert!(w == 0 || h == 0 || iterations > 32 || radius > 16, "{e}"),
        }
    }
}

#[test]
fn shell_normals_share_the_blob_angle_convention() {
    // At the ends of an ellipse's major axis the normal is the major axis, so
    // the shell and Blob::orientation must agree (both from +x toward +y).
    for deg in [-60.0f64, -20.0, 30.0, 75.0] {
        let a = deg.to_radians();
        let (cx, cy, major) = (100.0, 100.0, 60.0);
        let img = ellipse(200, 200, cx, cy, major, 25.0, a);
        let blob = vgr_vision::label_blobs(&img).blobs[0].clone();
        let b = shell(&img);
        let tip = (cx + (major - 0.5) * a.cos(), cy + (major - 0.5) * a.sin());
        let (x, y, theta) = boundary_pixels(&b)
            .into_iter()
            .min_by(|p, q| {
                let d =
                    |r: &(u32, u32, f64)| (f64::from(r.0) - tip.0).hypot(f64::from(r.1) - tip.1);
                d(p).total_cmp(&d(q))
            })
            .unwrap();
        // The tip's radius of curvature is b²/a ≈ 10 px: half a pixel along the
        // contour already turns the normal by ~3°.
        assert!(
            orientation_diff(theta, blob.orientation).to_degrees() < 5.0,
            "{deg}°: normal at ({x},{y}) is {}°",
            theta.to_degrees()
        );
    }
}
