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
use crate::raster::Raster;

/// Clearance along the axis before a finger's face that is not counted, px.
const CONTACT_CLEARANCE: f64 = 1.0;

/// Counts part pixels under both fingers' swept footprints of the grasp
/// `p1`–`p2`, sampling the regions at one-pixel spacing; stops counting once
/// the count exceeds `tolerance` (the answer is then "collision" anyway).
pub(crate) fn swept_part_pixels(
    raster: &Raster<'_>,
    p1: (f64, f64),
    p2: (f64, f64),
    gripper: &Gripper,
    tolerance: u32,
) -> u32 {
    let (dx, dy) = (p2.0 - p1.0, p2.1 - p1.1);
    let width = dx.hypot(dy);
    if width <= 0.0 {
        return 0;
    }
    let a = (dx / width, dy / width);
    let b = (-a.1, a.0);
    let c = ((p1.0 + p2.0) / 2.0, (p1.1 + p2.1) / 2.0);
    let s_from = width / 2.0 + CONTACT_CLEARANCE;
    let s_to = gripper.max_opening.max(width) / 2.0 + gripper.finger_depth;
    let half_f = gripper.finger_width / 2.0;
    let s_steps = (s_to - s_from).max(0.0).ceil() as i32;
    let t_steps = gripper.finger_width.ceil() as i32;
    let mut count = 0u32;
    for side in [1.0, -1.0] {
        for i in 0..s_steps {
            let s = side * (s_from + f64::from(i) + 0.5).min(s_to);
            for j in 0..t_steps {
                let t = (-half_f + f64::from(j) + 0.5).min(half_f);
                let x = (c.0 + s * a.0 + t * b.0).round() as i32;
                let y = (c.1 + s * a.1 + t * b.1).round() as i32;
                if raster.is_part(x, y) {
                    count += 1;
                    if count > tolerance {
                        return count;
                    }
                }
            }
        }
    }
    count
}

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
        // A bar 20 px wide (x 50..=69), grasped across x at y = 40.
        let bar = image(&[(50, 20, 20, 40)]);
        let r = Raster::new(&bar);
        assert_eq!(
            swept_part_pixels(&r, (50.0, 40.0), (69.0, 40.0), &g, 1000),
            0
        );
        // A 3×3 post between the open finger (|s| >= 20) and the contact
        // (|s| = 9.5): from the centre 59.5, x in 73..=75 is s in 13.5..15.5.
        let post = image(&[(50, 20, 20, 40), (73, 39, 3, 3)]);
        let r = Raster::new(&post);
        assert_eq!(
            swept_part_pixels(&r, (50.0, 40.0), (69.0, 40.0), &g, 1000),
            9
        );
        // The same post beyond the finger's outer face (s > 20 + 6) is free.
        let far = image(&[(50, 20, 20, 40), (88, 39, 3, 3)]);
        let r = Raster::new(&far);
        assert_eq!(
            swept_part_pixels(&r, (50.0, 40.0), (69.0, 40.0), &g, 1000),
            0
        );
        // Outside the finger's width (|t| > 4) too.
        let aside = image(&[(50, 20, 20, 40), (73, 46, 3, 3)]);
        let r = Raster::new(&aside);
        assert_eq!(
            swept_part_pixels(&r, (50.0, 40.0), (69.0, 40.0), &g, 1000),
            0
        );
    }
}
