//! Blob features against shapes drawn with known geometry.

mod common;

use common::*;
use image::{GrayImage, Luma};
use std::f64::consts::PI;
use vgr_vision::{Blob, VisionError, label_blobs, polygon_angle, polygon_angle_from_moments};

fn only_blob(img: &GrayImage) -> Blob {
    let l = label_blobs(img);
    assert_eq!(l.blobs.len(), 1, "expected one blob");
    l.blobs[0].clone()
}

/// The centroid equals the mean of the drawn pixels (exactly, up to rounding)
/// and lies within `tol` of the analytic centre of the continuous shape: the
/// gap is the shape's digitisation (each edge pixel is all-or-nothing, so a
/// disc of radius r drawn off-grid moves by ~0.3/√r px), which shrinks as the
/// shape grows.
fn assert_centroid(b: &Blob, img: &GrayImage, analytic: (f64, f64), tol: f64) {
    let exact = pixel_centroid(img);
    let e = (b.centroid.0 - exact.0).hypot(b.centroid.1 - exact.1);
    assert!(
        e < 1e-9,
        "centroid {:?} vs pixel mean {:?}",
        b.centroid,
        exact
    );
    let d = (b.centroid.0 - analytic.0).hypot(b.centroid.1 - analytic.1);
    assert!(
        d <= tol,
        "centroid {:?} vs analytic {:?} ({d} px)",
        b.centroid,
        analytic
    );
}

#[test]
fn disc_area_centroid_and_compactness() {
    for (i, r) in [20.0, 23.5, 30.0, 41.2, 60.0, 80.0, 100.0]
        .into_iter()
        .enumerate()
    {
        let (cx, cy) = (120.0 + 0.37 * i as f64, 115.0 - 0.29 * i as f64);
        let img = disc(240, 230, cx, cy, r);
        let b = only_blob(&img);
        assert_eq!(b.area, count(&img));
        assert_centroid(&b, &img, (cx, cy), if r >= 60.0 { 0.05 } else { 0.1 });
        let c = b.compactness();
        assert!((1.0..=1.08).contains(&c), "r = {r}: compactness {c}");
        assert!(b.circularity() > 0.92, "r = {r}");
        let rel = b.perimeter_length / (2.0 * PI * r) - 1.0;
        assert!(
            rel.abs() < 0.03,
            "r = {r}: length {} vs {}",
            b.perimeter_length,
            2.0 * PI * r
        );
        assert!(
            (b.squareness() - 2.0 / PI.sqrt()).abs() < 0.05,
            "r = {r}: squareness {}",
            b.squareness()
        );
        assert_eq!(b.bbox.width(), b.bbox.height());
    }
}

#[test]
fn ellipse_moments_and_inertial_angle() {
    let (cx, cy, a, b) = (100.2, 90.6, 60.0, 22.0);
    for deg in (-85..=90).step_by(5) {
        let angle = f64::from(deg).to_radians();
        let img = ellipse(200, 180, cx, cy, a, b, angle);
        let blob = only_blob(&img);
        assert_eq!(blob.area, count(&img));
        assert_centroid(&blob, &img, (cx, cy), 0.1);
        let err = orientation_diff(blob.orientation, angle).to_degrees();
        assert!(
            err < 0.5,
            "{deg}°: orientation {}°",
            blob.orientation.to_degrees()
        );
        assert!(blob.orientation > -PI / 2.0 && blob.orientation <= PI / 2.0);
        // Second moments of a filled ellipse: μ20/A along its axes = a²/4, b²/4.
        let (major, minor) = blob.axes();
        assert!(
            (major - a).abs() < 0.6 && (minor - b).abs() < 0.6,
            "axes {major}, {minor}"
        );
        // Ramanujan's perimeter of the ellipse.
        let h = ((a - b) / (a + b)).powi(2);
        let ramanujan = PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
        let rel = blob.perimeter_length / ramanujan - 1.0;
        assert!(
            rel.abs() < 0.04,
            "{deg}°: length {} vs {ramanujan}",
            blob.perimeter_length
        );
    }
}

#[test]
fn rotated_rectangle_and_square() {
    let (cx, cy) = (100.4, 95.3);
    for deg in (0..180).step_by(7) {
        let angle = f64::from(deg).to_radians();
        // An 90×24 bar: elongated, so its inertial angle is defined.
        let (c, s) = (angle.cos(), angle.sin());
        let corners: Vec<(f64, f64)> = [(-45.0, -12.0), (45.0, -12.0), (45.0, 12.0), (-45.0, 12.0)]
            .iter()
            .map(|&(u, v)| (cx + u * c - v * s, cy + u * s + v * c))
            .collect();
        let img = polygon(200, 190, &corners);
        let b = only_blob(&img);
        assert_eq!(b.area, count(&img));
        assert!((b.area as f64 - 90.0 * 24.0).abs() < 60.0);
        // Straight edges digitise in whole columns at 0° and 90°.
        assert_centroid(&b, &img, (cx, cy), 0.35);
        assert!(
            orientation_diff(b.orientation, angle).to_degrees() < 0.5,
            "{deg}°: {}",
            b.orientation.to_degrees()
        );
        // The square has isotropic second moments: no inertial angle, and a
        // squareness near 1.
        let sq = polygon(200, 190, &regular_polygon(4, cx, cy, 50.0, angle));
        let b = only_blob(&sq);
        assert_centroid(&b, &sq, (cx, cy), 0.35);
        let (major, minor) = b.axes();
        assert!((major - minor) / major < 0.01);
        assert!(
            (b.squareness() - 1.0).abs() < 0.08,
            "{deg}°: squareness {}",
            b.squareness()
        );
        assert!(
            (b.compactness() - 4.0 / PI).abs() < 0.12,
            "{deg}°: compactness {}",
            b.compactness()
        );
    }
}

#[test]
fn axis_aligned_square_counts() {
    let img = GrayImage::from_fn(50, 50, |x, y| {
        Luma([if (10..40).contains(&x) && (5..35).contains(&y) {
            255
        } else {
            0
        }])
    });
    let b = only_blob(&img);
    assert_eq!(b.area, 900);
    assert_eq!(b.perimeter, 4 * 30 - 4);
    assert_eq!(b.centroid, (24.5, 19.5));
    assert_eq!(
        (b.bbox.left, b.bbox.right, b.bbox.top, b.bbox.bottom),
        (10, 39, 5, 34)
    );
    assert_eq!(b.seed, (10, 5));
    // μ20 = A·(s² − 1)/12 for s pixel columns.
    assert!((b.moments.mu20 - 900.0 * (900.0 - 1.0) / 12.0).abs() < 1e-6);
    assert!(b.moments.mu11.abs() < 1e-9);
    assert!(!b.touches_border);
}

#[test]
fn hexagon_l_bracket_and_ring() {
    let hex = regular_polygon(6, 80.3, 70.7, 45.0, 0.2);
    let img = polygon(160, 150, &hex);
    let b = only_blob(&img);
    assert_eq!(b.area, count(&img));
    assert!((b.area as f64 - polygon_area(&hex)).abs() < 0.01 * polygon_area(&hex));
    assert_centroid(&b, &img, (80.3, 70.7), 0.1);

    // L bracket: a 60×15 foot and a 15×45 upright, pixel-aligned, so the
    // centroid is the area-weighted mean of the two rectangles' centres.
    let img = GrayImage::from_fn(100, 100, |x, y| {
        let foot = (10..70).contains(&x) && (60..75).contains(&y);
        let upright = (10..25).contains(&x) && (15..60).contains(&y);
        Luma([if foot || upright { 255 } else { 0 }])
    });
    let b = only_blob(&img);
    assert_eq!(b.area, 60 * 15 + 15 * 45);
    let (a1, a2) = (900.0, 675.0);
    let expected = (
        (a1 * 39.5 + a2 * 17.0) / (a1 + a2),
        (a1 * 67.0 + a2 * 37.0) / (a1 + a2),
    );
    assert_centroid(&b, &img, expected, 1e-9);
    // Perimeter count: the 4-neighbour boundary of an L is its outline, 2·(60 + 60) − 4 − ... counted directly.
    let direct = img
        .enumerate_pixels()
        .filter(|(x, y, p)| {
            p[0] != 0
                && [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .any(|(dx, dy)| {
                        let (nx, ny) = (*x as i64 + dx, *y as i64 + dy);
                        img.get_pixel(nx as u32, ny as u32)[0] == 0
                    })
        })
        .count() as u64;
    assert_eq!(b.perimeter, direct);

    // Ring: area excludes the hole; the hole's edge adds to the boundary count
    // but not to the outer contour length.
    let outer = disc(140, 140, 70.2, 69.6, 50.0);
    let ring = minus(&outer, &disc(140, 140, 70.2, 69.6, 25.0));
    let b = only_blob(&ring);
    let solid = only_blob(&outer);
    assert_eq!(b.area, count(&ring));
    assert_centroid(&b, &ring, (70.2, 69.6), 0.1);
    assert!(b.perimeter > solid.perimeter + 100);
    assert!((b.perimeter_length - solid.perimeter_length).abs() < 1e-9);
    // The hole is a separate background region: labelling sees one blob.
    assert_eq!(label_blobs(&ring).blobs.len(), 1);
}

/// Truth rotation ψ (side-normal angle) folded as the bounding box sees it.
fn bbox_fold(psi: f64, n: u32) -> f64 {
    let n = f64::from(n);
    let period = if (n as u32).is_multiple_of(2) {
        2.0 * PI / n
    } else {
        PI / n
    };
    let m = psi.rem_euclid(period);
    m.min(period - m)
}

/// Side normals at ψ: vertices at ψ + π/n.
fn ngon(n: u32, psi: f64, r: f64) -> GrayImage {
    polygon(
        200,
        200,
        &regular_polygon(n as usize, 100.3, 99.6, r, psi + PI / f64::from(n)),
    )
}

#[test]
fn polygon_angle_of_squares_and_hexagons() {
    for n in [4u32, 6] {
        let mut worst_moments: f64 = 0.0;
        let mut worst_bbox_mid: f64 = 0.0;
        let mut worst_bbox: f64 = 0.0;
        for deg in 0..360 {
            let psi = f64::from(deg).to_radians();
            let img = ngon(n, psi, 70.0);
            let labelling = label_blobs(&img);
            let blob = &labelling.blobs[0];
            let period = 2.0 * PI / f64::from(n);
            let m = polygon_angle_from_moments(&labelling, 1, n).unwrap();
            assert!((0.0..period).contains(&m));
            let d = (m - psi).rem_euclid(period);
            worst_moments = worst_moments.max(d.min(period - d).to_degrees());
            let b = polygon_angle(blob, n).unwrap();
            assert!((0.0..=PI / f64::from(n)).contains(&b));
            let truth = bbox_fold(psi, n);
            let e = (b - truth).abs().to_degrees();
            worst_bbox = worst_bbox.max(e);
            // The width is stationary at ψ' = π/n (a vertex on the x axis).
            if truth.to_degrees() < 180.0 / f64::from(n) - 10.0 {
                worst_bbox_mid = worst_bbox_mid.max(e);
            }
        }
        println!(
            "n={n}: moments {worst_moments:.2}°, bbox mid {worst_bbox_mid:.2}°, bbox all {worst_bbox:.2}°"
        );
        assert!(worst_moments < 2.0, "n = {n}: moments {worst_moments}°");
        assert!(
            worst_bbox_mid < 2.5,
            "n = {n}: bbox (mid) {worst_bbox_mid}°"
        );
        assert!(worst_bbox < 9.0, "n = {n}: bbox (ends) {worst_bbox}°");
    }
}

#[test]
fn polygon_angle_of_triangles_uses_the_odd_fold() {
    for deg in (0..120).step_by(3) {
        let psi = f64::from(deg).to_radians();
        let img = ngon(3, psi, 70.0);
        let labelling = label_blobs(&img);
        let b = polygon_angle(&labelling.blobs[0], 3).unwrap();
        let truth = bbox_fold(psi, 3);
        if truth.to_degrees() < 20.0 {
            assert!(
                (b - truth).abs().to_degrees() < 2.5,
                "{deg}°: {} vs {}",
                b.to_degrees(),
                truth.to_degrees()
            );
        }
        let m = polygon_angle_from_moments(&labelling, 1, 3).unwrap();
        let period = 2.0 * PI / 3.0;
        let d = (m - psi).rem_euclid(period);
        assert!(
            d.min(period - d).to_degrees() < 2.0,
            "{deg}°: moments {}",
            m.to_degrees()
        );
    }
}

#[test]
fn polygon_angle_errors() {
    let img = disc(100, 100, 50.0, 50.0, 30.0);
    let l = label_blobs(&img);
    assert!(matches!(
        polygon_angle(&l.blobs[0], 2),
        Err(VisionError::InvalidParameter { .. })
    ));
    assert!(matches!(
        polygon_angle_from_moments(&l, 1, 4),
        Err(VisionError::NoOrientation { sides: 4 })
    ));
    assert!(matches!(
        polygon_angle_from_moments(&l, 2, 4),
        Err(VisionError::InvalidParameter { .. })
    ));
    assert!(matches!(
        polygon_angle_from_moments(&l, 0, 4),
        Err(VisionError::InvalidParameter { .. })
    ));
}
