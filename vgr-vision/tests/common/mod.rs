//! Synthetic shapes with known geometry, drawn by sampling pixel centres.
#![allow(dead_code)]

use image::{GrayImage, Luma};

/// A disc of radius `r` centred at `(cx, cy)`: pixel (x, y) is set when its
/// centre lies inside.
pub fn disc(w: u32, h: u32, cx: f64, cy: f64, r: f64) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
        Luma([if dx * dx + dy * dy <= r * r { 255 } else { 0 }])
    })
}

/// An ellipse with semi-axes `a`, `b`, major axis at `angle` (rad, from +x
/// towards +y in pixel coordinates).
pub fn ellipse(w: u32, h: u32, cx: f64, cy: f64, a: f64, b: f64, angle: f64) -> GrayImage {
    let (s, c) = angle.sin_cos();
    GrayImage::from_fn(w, h, |x, y| {
        let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
        let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
        Luma([if (u / a).powi(2) + (v / b).powi(2) <= 1.0 {
            255
        } else {
            0
        }])
    })
}

/// Vertices of a regular n-gon with circumradius `r`, first vertex at `angle`.
pub fn regular_polygon(n: usize, cx: f64, cy: f64, r: f64, angle: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let t = angle + std::f64::consts::TAU * k as f64 / n as f64;
            (cx + r * t.cos(), cy + r * t.sin())
        })
        .collect()
}

/// A filled polygon (even-odd rule on pixel centres).
pub fn polygon(w: u32, h: u32, vertices: &[(f64, f64)]) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        Luma([if inside(vertices, f64::from(x), f64::from(y)) {
            255
        } else {
            0
        }])
    })
}

/// Even-odd point-in-polygon test.
pub fn inside(vertices: &[(f64, f64)], px: f64, py: f64) -> bool {
    let mut inside = false;
    let n = vertices.len();
    for i in 0..n {
        let (xi, yi) = vertices[i];
        let (xj, yj) = vertices[(i + n - 1) % n];
        if (yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi {
            inside = !inside;
        }
    }
    inside
}

/// Area of a polygon (shoelace).
pub fn polygon_area(vertices: &[(f64, f64)]) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|i| {
            let (x0, y0) = vertices[i];
            let (x1, y1) = vertices[(i + 1) % n];
            x0 * y1 - x1 * y0
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

/// Number of set pixels.
pub fn count(image: &GrayImage) -> u64 {
    image.pixels().filter(|p| p[0] != 0).count() as u64
}

/// Mean position of set pixels.
pub fn pixel_centroid(image: &GrayImage) -> (f64, f64) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (x, y, p) in image.enumerate_pixels() {
        if p[0] != 0 {
            sx += f64::from(x);
            sy += f64::from(y);
            n += 1.0;
        }
    }
    (sx / n, sy / n)
}

/// Pixel-wise union of two masks of equal size.
pub fn union(a: &GrayImage, b: &GrayImage) -> GrayImage {
    GrayImage::from_fn(a.width(), a.height(), |x, y| {
        Luma([a.get_pixel(x, y)[0].max(b.get_pixel(x, y)[0])])
    })
}

/// Pixel-wise `a and not b`.
pub fn minus(a: &GrayImage, b: &GrayImage) -> GrayImage {
    GrayImage::from_fn(a.width(), a.height(), |x, y| {
        Luma([if b.get_pixel(x, y)[0] != 0 {
            0
        } else {
            a.get_pixel(x, y)[0]
        }])
    })
}

/// Inverts a gray image.
pub fn invert(a: &GrayImage) -> GrayImage {
    GrayImage::from_fn(a.width(), a.height(), |x, y| {
        Luma([255 - a.get_pixel(x, y)[0]])
    })
}

/// Angle between two orientations modulo π, in radians, in `[0, π/2]`.
pub fn orientation_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}

/// Bresenham line from `(x0, y0)` to `(x1, y1)`, inclusive, as signed pixels.
pub fn bresenham(x0: i64, y0: i64, x1: i64, y1: i64) -> Vec<(i64, i64)> {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    let mut out = Vec::new();
    loop {
        out.push((x, y));
        if x == x1 && y == y1 {
            return out;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

pub mod scenes;
