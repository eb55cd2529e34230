//! Helpers shared by the vgr-grasp integration tests: the shapes, the
//! boundary image, and the independent geometric check of a grasp.
#![allow(dead_code)]

pub mod shapes;

use image::GrayImage;
use vgr_grasp::{Grasp, Gripper, PlannerConfig};
use vgr_vision::{BoundaryImage, ShellParams, boundary_image};

/// The boundary image of a mask with the vision defaults.
pub fn shell(mask: &GrayImage) -> BoundaryImage {
    boundary_image(mask, &ShellParams::default()).expect("valid mask")
}

/// Checks a returned grasp against the image with geometry written
/// independently of the planner: both contacts on the boundary, the segment
/// between them inside the part, the width within the gripper, and neither
/// finger's footprint (open jaw, and the band it sweeps while closing) over
/// the part beyond the tolerance. Returns what failed.
pub fn check_grasp(
    img: &BoundaryImage,
    g: &Grasp,
    gripper: &Gripper,
    config: &PlannerConfig,
) -> Result<(), String> {
    let px = |p: (f64, f64)| (p.0.round() as u32, p.1.round() as u32);
    let (a, b) = (px(g.p1), px(g.p2));
    if !img.is_boundary(a.0, a.1) || !img.is_boundary(b.0, b.1) {
        return Err(format!("contact off the boundary: {:?} {:?}", g.p1, g.p2));
    }
    let (dx, dy) = (g.p2.0 - g.p1.0, g.p2.1 - g.p1.1);
    let width = dx.hypot(dy);
    if (width - g.width).abs() > 1e-9 {
        return Err(format!("width {} but contacts {width} apart", g.width));
    }
    if width > gripper.max_opening || width < gripper.min_opening {
        return Err(format!("width {width} outside the gripper"));
    }
    let angle = dy.atan2(dx);
    let folded = (g.angle - angle).rem_euclid(std::f64::consts::PI);
    if folded.min(std::f64::consts::PI - folded) > 1e-9
        || !(-std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2).contains(&g.angle)
    {
        return Err(format!("angle {} for a line at {angle}", g.angle));
    }
    // Segment inside: every 0.25-px step lands on a part pixel, or on a pixel
    // that touches the part diagonally when the line cuts a staircase corner.
    let steps = (width * 4.0).ceil() as u32;
    for i in 0..=steps {
        let t = f64::from(i) / f64::from(steps);
        let (x, y) = (g.p1.0 + t * dx, g.p1.1 + t * dy);
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        let part = |x: i64, y: i64| x >= 0 && y >= 0 && img.is_part(x as u32, y as u32);
        let near_part = part(xi, yi)
            || (part(x.floor() as i64, y.floor() as i64) && part(x.ceil() as i64, y.ceil() as i64))
            || (part(x.floor() as i64, y.ceil() as i64) && part(x.ceil() as i64, y.floor() as i64));
        if !near_part {
            return Err(format!("segment leaves the part at ({x:.1}, {y:.1})"));
        }
    }
    // Fingers: pixel centres in |t| <= F/2 − 0.5 and
    // w/2 + 1.5 <= |s| <= M/2 + D − 0.5 (half a pixel inside the planner's
    // region, so rounding differences cannot matter).
    let (ax, ay) = (dx / width, dy / width);
    let c = ((g.p1.0 + g.p2.0) / 2.0, (g.p1.1 + g.p2.1) / 2.0);
    let s_max = gripper.max_opening / 2.0 + gripper.finger_depth - 0.5;
    let t_max = gripper.finger_width / 2.0 - 0.5;
    let reach = (s_max + t_max + 2.0).ceil() as i64;
    let mut under = 0u32;
    for y in (c.1 as i64 - reach)..=(c.1 as i64 + reach) {
        for x in (c.0 as i64 - reach)..=(c.0 as i64 + reach) {
            if x < 0 || y < 0 || !img.is_part(x as u32, y as u32) {
                continue;
            }
            let (rx, ry) = (x as f64 - c.0, y as f64 - c.1);
            let s = (rx * ax + ry * ay).abs();
            let t = (-rx * ay + ry * ax).abs();
            if t <= t_max && s >= width / 2.0 + 1.5 && s <= s_max {
                under += 1;
            }
        }
    }
    if under > config.collision_tolerance {
        return Err(format!("{under} part pixels under the fingers"));
    }
    Ok(())
}

/// A hand-made grasp between two contacts (features zero, opening unset).
pub fn grasp_between(p1: (f64, f64), p2: (f64, f64)) -> Grasp {
    let (dx, dy) = (p2.0 - p1.0, p2.1 - p1.1);
    Grasp {
        p1,
        p2,
        center: ((p1.0 + p2.0) / 2.0, (p1.1 + p2.1) / 2.0),
        angle: dy.atan2(dx),
        width: dx.hypot(dy),
        cost: 0.0,
        curvature: 0.0,
        parallelism: 0.0,
        center_distance: 0.0,
        level: 1,
        force_closure: true,
        opening: 0.0,
    }
}

/// Distance from a point to the grasp line.
pub fn line_distance(g: &Grasp, p: (f64, f64)) -> f64 {
    let (dx, dy) = (g.p2.0 - g.p1.0, g.p2.1 - g.p1.1);
    ((p.0 - g.p1.0) * dy - (p.1 - g.p1.1) * dx).abs() / dx.hypot(dy)
}
