//! The gripper collision window (§5.5), made consistent with how the jaw
//! moves: it opens fully, descends, then closes.
//!
//! In grasp-axis coordinates (s along the axis from the grasp centre, t
//! across it) finger 2 descends onto `s ∈ [M/2, M/2 + D]` (M the full
//! opening, D the finger depth) and then slides in to the contact at `s = w/2`
//! (w the grasp width); finger 1 mirrors it at negative s. Every part pixel
//! the finger covers on the way — the region `w/2 + ε < |s| <= M/2 + D`,
//! `|t| <= F/2` (F the finger width) — blocks the grasp: at the open jaw it
//! is a landing on the part, in between it stops the close short of the
//! contact. `ε` = 1 px leaves out the contact's own surface pixels, which a
//! quantised normal can tilt a pixel into the finger's face.

use crate::gripper::Gripper;
use crate::obstacles::Obstacles;
use crate::raster::Raster;

/// Clearance along the axis before a finger's face that is not counted, px.
const CONTACT_CLEARANCE: f64 = 1.0;

/// Counts part pixels under both fingers' swept footprints of the grasp
/// `p1`–`p2`, sampling the regions at one-pixel spacing; stops counting once
/// the count exceeds `tolerance` (the answer is then "collision" anyway).
/// `part_box` (half-open left, top, right, bottom) holds every part pixel:
/// the footprints are only sampled as far out along the axis as it reaches.
/// `opening` is the jaw opening at the approach (`Grasp::opening`).
pub(crate) fn swept_part_pixels(
    raster: &Raster<'_>,
    p1: (f64, f64),
    p2: (f64, f64),
    gripper: &Gripper,
    tolerance: u32,
    part_box: (i32, i32, i32, i32),
    opening: f64,
) -> u32 {
    let (width, height) = (raster.width, raster.height);
    swept_pixels(
        |x, y| raster.is_part(x, y),
        (width, height),
        CONTACT_CLEARANCE,
        p1,
        p2,
        gripper,
        tolerance,
        part_box,
        opening,
    )
}

/// Counts obstacle pixels under both fingers' swept footprints, as
/// [`swept_part_pixels`] counts part pixels: the same region, sampled over
/// the whole image (a neighbour can lie anywhere along the fingers' path),
/// from the contacts themselves out.
pub(crate) fn swept_obstacle_pixels(
    obstacles: &Obstacles,
    p1: (f64, f64),
    p2: (f64, f64),
    gripper: &Gripper,
    tolerance: u32,
    opening: f64,
) -> u32 {
    let (w, h) = obstacles.dimensions();
    let (w, h) = (
        i32::try_from(w).unwrap_or(i32::MAX),
        i32::try_from(h).unwrap_or(i32::MAX),
    );
    // No contact clearance: a neighbour's pixel next to the contact is a
    // neighbour all the same. The region grows by half a pixel across and
    // at the outer face, so a pixel whose centre lies on the finger's edge
    // (which the fingers touch) is sampled too.
    let inflated = Gripper {
        finger_width: gripper.finger_width + 1.0,
        finger_depth: gripper.finger_depth + 0.5,
        ..*gripper
    };
    swept_pixels(
        |x, y| obstacles.is_occupied(x, y),
        (w, h),
        0.0,
        p1,
        p2,
        &inflated,
        tolerance,
        (0, 0, w, h),
        opening,
    )
}

/// Counts obstacle pixels under the gripper body's footprint of the grasp
/// `p1`–`p2` (see [`Obstacles::with_body`] and
/// [`Obstacles::with_body_among`]), up to `tolerance + 1`.
pub(crate) fn body_obstacle_pixels(
    obstacles: &Obstacles,
    p1: (f64, f64),
    p2: (f64, f64),
    tolerance: u32,
) -> u32 {
    let Some([half_length, half_width]) = obstacles.body() else {
        return 0;
    };
    let (dx, dy) = (p2.0 - p1.0, p2.1 - p1.1);
    let width = (dx * dx + dy * dy).sqrt();
    if width <= 0.0 {
        return 0;
    }
    let (ax, ay) = (dx / width, dy / width);
    let c = ((p1.0 + p2.0) / 2.0, (p1.1 + p2.1) / 2.0);
    let (w, h) = obstacles.dimensions();
    // The body's bounding box in the image, clipped: every pixel in it is
    // tested against the rotated rectangle.
    let reach = half_length.hypot(half_width) + 1.0;
    let x0 = (c.0 - reach).floor().max(0.0) as i64;
    let x1 = (c.0 + reach).ceil().min(f64::from(w)) as i64;
    let y0 = (c.1 - reach).floor().max(0.0) as i64;
    let y1 = (c.1 + reach).ceil().min(f64::from(h)) as i64;
    let mut count = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let (rx, ry) = (x as f64 - c.0, y as f64 - c.1);
            let (s, t) = (rx * ax + ry * ay, -rx * ay + ry * ax);
            if s.abs() <= half_length
                && t.abs() <= half_width
                && obstacles.is_body_occupied(x as i32, y as i32)
            {
                count += 1;
                if count > tolerance {
                    return count;
                }
            }
        }
    }
    count
}

/// The sweep itself, over any occupancy test on an image of `size`.
#[allow(clippy::too_many_arguments)]
fn swept_pixels(
    occupied: impl Fn(i32, i32) -> bool,
    size: (i32, i32),
    contact_clearance: f64,
    p1: (f64, f64),
    p2: (f64, f64),
    gripper: &Gripper,
    tolerance: u32,
    part_box: (i32, i32, i32, i32),
    opening: f64,
) -> u32 {
    let (dx, dy) = (p2.0 - p1.0, p2.1 - p1.1);
    let width = (dx * dx + dy * dy).sqrt();
    if width <= 0.0 {
        return 0;
    }
    let a = (dx / width, dy / width);
    let b = (-a.1, a.0);
    let c = ((p1.0 + p2.0) / 2.0, (p1.1 + p2.1) / 2.0);
    // The centre lies inside the image, so nothing beyond the image diagonal
    // from it is on the image: clip there (an enormous gripper would
    // otherwise sample millions of off-image points).
    let diagonal = f64::from(size.0).hypot(f64::from(size.1)) + 1.0;
    let s_from = width / 2.0 + contact_clearance;
    // Beyond the part's box along the axis there is nothing to hit.
    let (left, top, right, bottom) = part_box;
    let reach = [(left, top), (right, top), (left, bottom), (right, bottom)]
        .iter()
        .map(|&(x, y)| ((f64::from(x) - c.0) * a.0 + (f64::from(y) - c.1) * a.1).abs())
        .fold(0.0, f64::max)
        + 1.0;
    let s_to = (opening.max(width) / 2.0 + gripper.finger_depth)
        .min(diagonal)
        .min(reach);
    if s_to <= s_from {
        return 0;
    }
    // Sample centres at near-unit spacing, all strictly inside the region.
    let s_steps = (s_to - s_from).round().max(1.0);
    let s_step = (s_to - s_from) / s_steps;
    let finger_width = gripper.finger_width.min(2.0 * diagonal);
    let t_steps = finger_width.round().max(1.0);
    let t_step = finger_width / t_steps;
    let half_t = finger_width / 2.0;
    let fixed = |v: f64| (v * FIXED_ONE) as i64;
    let mut count = 0u32;
    for side in [1.0, -1.0] {
        // 16.16 fixed point, stepped incrementally (see `opposite::Ray`).
        let (sa, tb) = (
            (side * s_step * a.0, side * s_step * a.1),
            (t_step * b.0, t_step * b.1),
        );
        let (sdx, sdy) = (fixed(sa.0), fixed(sa.1));
        let (tdx, tdy) = (fixed(tb.0), fixed(tb.1));
        let s0 = side * (s_from + s_step / 2.0);
        let t0 = -half_t + t_step / 2.0;
        let mut row_x = fixed(c.0 + s0 * a.0 + t0 * b.0) + FIXED_HALF;
        let mut row_y = fixed(c.1 + s0 * a.1 + t0 * b.1) + FIXED_HALF;
        for _ in 0..s_steps as i32 {
            let (mut x, mut y) = (row_x, row_y);
            for _ in 0..t_steps as i32 {
                if occupied((x >> 16) as i32, (y >> 16) as i32) {
                    count += 1;
                    if count > tolerance {
                        return count;
                    }
                }
                x += tdx;
                y += tdy;
            }
            row_x += sdx;
            row_y += sdy;
        }
    }
    count
}

const FIXED_ONE: f64 = 65536.0;
const FIXED_HALF: i64 = 1 << 15;

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma};
    use vgr_vision::BoundaryImage;

    fn image(rects: &[(u32, u32, u32, u32)]) -> BoundaryImage {
        let mut img = GrayImage::new(120, 80);
        for &(x0, y0, w, h) in rects {
            for y in y0..y0 + h {
                for x in x0..x0 + w {
                    img.put_pixel(x, y, Luma([255]));
                }
            }
        }
        BoundaryImage::from_encoded(img)
    }

    #[test]
    fn free_bar_has_no_collision_and_a_post_in_the_sweep_does() {
        let g = Gripper::new(2.0, 40.0, 8.0, 6.0);
        // Part pixels the open fingers sweep grasping across x at y = 40,
        // contacts at x = 50 and 69, every pixel counted (tolerance 1000).
        let swept = |rects: &[(u32, u32, u32, u32)]| {
            swept_part_pixels(
                &Raster::new(&image(rects)),
                (50.0, 40.0),
                (69.0, 40.0),
                &g,
                1000,
                (0, 0, 120, 80),
                g.max_opening,
            )
        };
        // A bar 20 px wide (x 50..=69), grasped across x at y = 40.
        let bar = (50, 20, 20, 40);
        assert_eq!(swept(&[bar]), 0);
        // A 3×3 post between the open finger (|s| >= 20) and the contact
        // (|s| = 9.5): from the centre 59.5, x in 73..=75 is s in 13.5..15.5.
        assert_eq!(swept(&[bar, (73, 39, 3, 3)]), 9);
        // The same post beyond the finger's outer face (s > 20 + 6) is free.
        assert_eq!(swept(&[bar, (88, 39, 3, 3)]), 0);
        // Outside the finger's width (|t| > 4) too.
        assert_eq!(swept(&[bar, (73, 46, 3, 3)]), 0);
    }
}
