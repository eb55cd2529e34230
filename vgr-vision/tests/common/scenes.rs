//! Synthetic real-scene images with a known part mask: a white board with a
//! lighting gradient, a textured carpet round it, shadows, printed parts, and
//! registered depth over a tilted or curved table. Shared by the scene tests
//! and the scene bench.
#![allow(dead_code)]

use image::{GrayImage, Luma, Rgb, RgbImage};
use vgr_vision::DepthImage;

/// A small deterministic hash noise in `[-1, 1]` per pixel and seed.
pub fn noise(x: u32, y: u32, seed: u32) -> f64 {
    let mut h =
        x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ seed.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    f64::from(h & 0xFFFF) / 32767.5 - 1.0
}

/// The part: an axis-aligned ellipse with semi-axes (a, b) centred at (cx, cy).
#[derive(Debug, Clone, Copy)]
pub struct Ellipse {
    pub cx: f64,
    pub cy: f64,
    pub a: f64,
    pub b: f64,
}

impl Ellipse {
    pub fn contains(&self, x: u32, y: u32) -> bool {
        let (dx, dy) = (
            (f64::from(x) - self.cx) / self.a,
            (f64::from(y) - self.cy) / self.b,
        );
        dx * dx + dy * dy <= 1.0
    }

    pub fn mask(&self, w: u32, h: u32) -> GrayImage {
        GrayImage::from_fn(w, h, |x, y| {
            Luma([if self.contains(x, y) { 255 } else { 0 }])
        })
    }
}

/// The scene's layout: a board inset `carpet` px from each edge, the part on it.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub w: u32,
    pub h: u32,
    pub carpet: u32,
    pub part: Ellipse,
}

impl Layout {
    pub fn standard(w: u32, h: u32) -> Layout {
        Layout {
            w,
            h,
            carpet: w / 10,
            part: Ellipse {
                cx: f64::from(w) * 0.45,
                cy: f64::from(h) * 0.55,
                a: f64::from(w) * 0.09,
                b: f64::from(h) * 0.07,
            },
        }
    }

    pub fn on_carpet(&self, x: u32, y: u32) -> bool {
        x < self.carpet || y < self.carpet / 2 || x >= self.w - self.carpet
    }
}

/// Carpet: brown with strong texture.
fn carpet(x: u32, y: u32) -> [f64; 3] {
    let t = 35.0 * noise(x / 2, y / 2, 7);
    [110.0 + t, 85.0 + t, 60.0 + t]
}

/// A white board lit from the left (brightness 85 % → 100 %), a shadow of
/// the part offset down and right, a part coloured `part(x, y)`.
pub fn colour_scene(
    layout: &Layout,
    part: impl Fn(u32, u32) -> [f64; 3],
    shadow: bool,
) -> RgbImage {
    let p = layout.part;
    let shadow_of = Ellipse {
        cx: p.cx + 8.0,
        cy: p.cy + 8.0,
        ..p
    };
    RgbImage::from_fn(layout.w, layout.h, |x, y| {
        let c = if layout.on_carpet(x, y) {
            carpet(x, y)
        } else if p.contains(x, y) {
            part(x, y)
        } else {
            let light = 0.85 + 0.15 * f64::from(x) / f64::from(layout.w);
            let dim = if shadow && shadow_of.contains(x, y) {
                0.72
            } else {
                1.0
            };
            let n = 3.0 * noise(x, y, 1);
            [
                236.0 * light * dim + n,
                234.0 * light * dim + n,
                228.0 * light * dim + n,
            ]
        };
        Rgb(c.map(|v| v.round().clamp(0.0, 255.0) as u8))
    })
}

/// A pale beige part (93 % of the board's brightness: no gray level
/// separates it) with blue and red print stripes.
pub fn printed_pale(x: u32, y: u32) -> [f64; 3] {
    match (x / 6 + y / 9) % 4 {
        0 => [40.0, 90.0, 200.0],
        1 => [210.0, 60.0, 50.0],
        _ => [230.0, 205.0, 170.0],
    }
}

/// A gray photo: a dark part on a board whose light falls off by 45 % from
/// left to right (one global level cannot separate it).
pub fn gradient_gray(layout: &Layout) -> GrayImage {
    GrayImage::from_fn(layout.w, layout.h, |x, y| {
        let light = 1.0 - 0.45 * f64::from(x) / f64::from(layout.w);
        let v = if layout.part.contains(x, y) {
            95.0
        } else {
            220.0
        } * light
            + 2.0 * noise(x, y, 3);
        Luma([v.round().clamp(0.0, 255.0) as u8])
    })
}

/// Depth in metres: a table surface from `table(x, y)`, the part `height` m
/// nearer, Gaussian-ish noise of `noise_m`, and the pixels `missing(x, y)`
/// says set to 0 or NaN alternately.
pub fn depth_scene(
    layout: &Layout,
    table: impl Fn(f64, f64) -> f64,
    height: f64,
    noise_m: f64,
    missing: impl Fn(u32, u32) -> bool,
) -> DepthImage {
    DepthImage::from_fn(layout.w, layout.h, |x, y| {
        if missing(x, y) {
            return Luma([if (x + y) % 2 == 0 { 0.0 } else { f32::NAN }]);
        }
        let mut d = table(f64::from(x), f64::from(y)) + noise_m * noise(x, y, 5);
        if layout.part.contains(x, y) {
            d -= height;
        }
        Luma([d as f32])
    })
}

/// Intersection over union of two masks' nonzero pixels.
pub fn mask_jaccard(a: &GrayImage, b: &GrayImage) -> f64 {
    let (mut inter, mut union) = (0u64, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (p, q) = (p[0] != 0, q[0] != 0);
        inter += u64::from(p && q);
        union += u64::from(p || q);
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}
