//! Synthetic parts of the four classes of thesis §8.2.2, drawn with known
//! geometry as binary masks (255 part, 0 background). Shared by the vgr-grasp
//! tests, the `grasp_levels` bench and the `planner_levels` example (included
//! by `#[path]`), so every figure comes from the same shapes.
#![allow(dead_code)]

use image::{GrayImage, Luma};
use imageproc::drawing::{draw_filled_circle_mut, draw_filled_ellipse_mut, draw_polygon_mut};
use imageproc::point::Point;

/// Frame size of the synthetic images (the eye-in-hand camera's).
pub const FRAME: (u32, u32) = (640, 480);

/// A filled polygon from (x, y) vertices (not closed: the first vertex is
/// not repeated).
pub fn polygon(size: (u32, u32), vertices: &[(f64, f64)]) -> GrayImage {
    let mut img = GrayImage::new(size.0, size.1);
    let pts: Vec<Point<i32>> = vertices
        .iter()
        .map(|&(x, y)| Point::new(x.round() as i32, y.round() as i32))
        .collect();
    draw_polygon_mut(&mut img, &pts, Luma([255]));
    img
}

/// A square of side `side` centred at `c`, turned by `angle` rad.
pub fn square(size: (u32, u32), c: (f64, f64), side: f64, angle: f64) -> GrayImage {
    let h = side / 2.0;
    let (s, co) = angle.sin_cos();
    let corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
        .map(|(x, y)| (c.0 + x * co - y * s, c.1 + x * s + y * co));
    polygon(size, &corners)
}

/// Overlapping ellipses (`true`) and rectangles, each `(x, y, a, b, _)`
/// centred at (x, y) with half-sides or semi-axes a, b.
pub fn blob(size: (u32, u32), parts: &[(i32, i32, i32, i32, bool)]) -> GrayImage {
    let mut img = GrayImage::new(size.0, size.1);
    for &(x, y, a, b, ellipse) in parts {
        if ellipse {
            draw_filled_ellipse_mut(&mut img, (x, y), a, b, Luma([255]));
        } else {
            imageproc::drawing::draw_filled_rect_mut(
                &mut img,
                imageproc::rect::Rect::at(x - a, y - b).of_size(2 * a as u32 + 1, 2 * b as u32 + 1),
                Luma([255]),
            );
        }
    }
    img
}

/// A disc of radius `r` centred at `c`.
pub fn circle(size: (u32, u32), c: (i32, i32), r: i32) -> GrayImage {
    let mut img = GrayImage::new(size.0, size.1);
    draw_filled_circle_mut(&mut img, c, r, Luma([255]));
    img
}

/// An L brace with its corner's outer vertex at `origin`: a horizontal arm
/// `long × thick` and a vertical arm `thick × long` going up.
pub fn l_brace(size: (u32, u32), origin: (f64, f64), long: f64, thick: f64) -> GrayImage {
    let (x, y) = origin;
    polygon(
        size,
        &[
            (x, y),
            (x + long, y),
            (x + long, y - thick),
            (x + thick, y - thick),
            (x + thick, y - long),
            (x, y - long),
        ],
    )
}

/// Several overlapping ellipses merged into one curved concave part
/// (the "very difficult target" of Fig. 39), around (320, 240).
pub fn merged_ellipses(size: (u32, u32)) -> GrayImage {
    let mut img = GrayImage::new(size.0, size.1);
    for &(cx, cy, a, b) in &[
        (300, 240, 90, 40),
        (370, 200, 35, 75),
        (250, 290, 50, 30),
        (340, 300, 60, 25),
        (230, 200, 30, 45),
    ] {
        draw_filled_ellipse_mut(&mut img, (cx, cy), a, b, Luma([255]));
    }
    img
}

/// A star-like concave polygon with uneven arms (the "complex polygon" of
/// Fig. 37), around (320, 240).
pub fn complex_polygon(size: (u32, u32)) -> GrayImage {
    let radii = [
        150.0, 70.0, 120.0, 85.0, 160.0, 60.0, 110.0, 90.0, 140.0, 75.0,
    ];
    let n = radii.len();
    let vertices: Vec<(f64, f64)> = radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU + 0.2;
            (320.0 + r * a.cos(), 240.0 + 0.8 * r * a.sin())
        })
        .collect();
    polygon(size, &vertices)
}

/// Centre of area of a mask (nonzero pixels), (u, v).
pub fn centroid(mask: &GrayImage) -> (f64, f64) {
    let (mut n, mut sx, mut sy) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y, p) in mask.enumerate_pixels() {
        if p[0] != 0 {
            n += 1.0;
            sx += f64::from(x);
            sy += f64::from(y);
        }
    }
    (sx / n.max(1.0), sy / n.max(1.0))
}

/// Bounding box of a mask's nonzero pixels: (left, top, right, bottom),
/// inclusive.
pub fn bbox(mask: &GrayImage) -> (u32, u32, u32, u32) {
    let mut b = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in mask.enumerate_pixels() {
        if p[0] != 0 {
            b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
    }
    b
}

/// The named classes used by the bench and the example, each with a gripper
/// opening (px) that fits the part's narrow way but not its wide way.
pub fn classes() -> Vec<(&'static str, GrayImage, f64)> {
    vec![
        ("square", square(FRAME, (320.0, 240.0), 160.0, 0.3), 200.0),
        ("circle", circle(FRAME, (320, 240), 90), 200.0),
        (
            "l_brace",
            l_brace(FRAME, (200.0, 360.0), 260.0, 70.0),
            120.0,
        ),
        ("complex_polygon", complex_polygon(FRAME), 150.0),
        ("merged_ellipses", merged_ellipses(FRAME), 130.0),
    ]
}
