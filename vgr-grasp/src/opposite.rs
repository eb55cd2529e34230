//! The opposite contact (§5.4.1.1): search along the surface normal at the
//! first contact, into the part, for the inside→outside transition.
//!
//! The line is sampled at unit steps, `q_k = round(p1 + k·d)`, so consecutive
//! samples are 8-neighbours and no pixel-wide gap can be stepped over. The
//! valid contact is the last part sample before the *first* background
//! sample: beyond a background gap the line has left the part (Fig. 15, the
//! invalid solution). A binary search between a part sample (lo) and a
//! background sample (hi) finds *a* transition in O(log N); for a concave part
//! it may be a far one, so the samples before it are checked and, at the
//! first background sample found, the search "perturbs and continues" there —
//! which makes the answer exactly what a pixel-by-pixel walk finds, at a cost
//! bounded by the gripper opening rather than the part.

use crate::raster::Raster;

/// Where the search ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Opposite {
    /// The first exit: the last part sample before the first background one.
    Contact((i32, i32)),
    /// The part runs on past `limit` steps along the line; the point is the
    /// transition the binary search found (for drawing only).
    BeyondLimit((i32, i32)),
}

/// The sampled line from a pixel along a unit direction, in 16.16 fixed
/// point: `at(k)` is the pixel nearest `p + k·d`. Fixed point because float
/// rounding is a libm call on baseline x86-64 and this is the planner's
/// innermost loop; the arithmetic shift floors negative (off-image)
/// coordinates correctly.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ray {
    x: i64,
    y: i64,
    dx: i64,
    dy: i64,
}

const ONE: f64 = 65536.0;
const HALF: i64 = 1 << 15;

impl Ray {
    pub fn new(p: (i32, i32), d: (f64, f64)) -> Self {
        Self {
            x: i64::from(p.0) << 16,
            y: i64::from(p.1) << 16,
            // Rounded half away from zero without a libm call.
            dx: (d.0 * ONE + 0.5f64.copysign(d.0)) as i64,
            dy: (d.1 * ONE + 0.5f64.copysign(d.1)) as i64,
        }
    }

    /// The digital segment from `p1` to `p2`: `max(|Δx|, |Δy|)` equal steps,
    /// each step truncated to 16.16 fixed point, so that sample `k` of the
    /// returned count is the pixel nearest `p1 + k·(p2 − p1)/steps`.
    pub fn segment(p1: (i32, i32), p2: (i32, i32)) -> (Self, i32) {
        let (dx, dy) = (i64::from(p2.0 - p1.0), i64::from(p2.1 - p1.1));
        let steps = dx.abs().max(dy.abs()).max(1);
        let ray = Self {
            x: i64::from(p1.0) << 16,
            y: i64::from(p1.1) << 16,
            dx: (dx << 16) / steps,
            dy: (dy << 16) / steps,
        };
        (ray, steps as i32)
    }

    /// The first `k` in `1..=last` whose sample is background, stepping the
    /// fixed-point position incrementally (the same integers as [`Ray::at`]).
    #[inline]
    pub fn first_background(&self, raster: &Raster<'_>, last: i32) -> Option<i32> {
        let (mut x, mut y) = (self.x + self.dx + HALF, self.y + self.dy + HALF);
        for k in 1..=last {
            if !raster.is_part((x >> 16) as i32, (y >> 16) as i32) {
                return Some(k);
            }
            x += self.dx;
            y += self.dy;
        }
        None
    }

    /// Sample `k` (k = 0 is the start pixel).
    #[inline]
    pub fn at(&self, k: i32) -> (i32, i32) {
        let k = i64::from(k);
        (
            ((self.x + k * self.dx + HALF) >> 16) as i32,
            ((self.y + k * self.dy + HALF) >> 16) as i32,
        )
    }
}

/// The unit normal at `p` pointing into the part, from the normal axis `n`
/// (a unit vector of either sign; image coordinates: u right, v down): probes three samples
/// each way and goes to the side with more part pixels; `None` when the two
/// sides tie (a one-pixel sliver, or a pixel inside a thick boundary).
pub(crate) fn inward_normal(
    raster: &Raster<'_>,
    p: (i32, i32),
    n: (f64, f64),
) -> Option<(f64, f64)> {
    let minus = (-n.0, -n.1);
    let count = |d: (f64, f64)| {
        let ray = Ray::new(p, d);
        (1..=3)
            .filter(|&k| {
                let q = ray.at(k);
                raster.is_part(q.0, q.1)
            })
            .count()
    };
    let (plus_count, minus_count) = (count(n), count(minus));
    match plus_count.cmp(&minus_count) {
        std::cmp::Ordering::Greater => Some(n),
        std::cmp::Ordering::Less => Some(minus),
        std::cmp::Ordering::Equal => None,
    }
}

/// Finds the opposite contact of `p1` along unit `d` (pointing into the
/// part), looking no further than `limit` steps for the first exit.
pub(crate) fn find_opposite(
    raster: &Raster<'_>,
    p1: (i32, i32),
    d: (f64, f64),
    limit: i32,
) -> Opposite {
    let ray = Ray::new(p1, d);
    let part = |k: i32| {
        let q = ray.at(k);
        raster.is_part(q.0, q.1)
    };
    // Beyond width + height steps the line is off the image: background.
    let mut lo = 0;
    let mut hi = raster.width.saturating_add(raster.height).max(2);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if part(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // `lo` is part, `hi` background. Check the samples between the start and
    // the transition (up to the limit) for an earlier exit.
    match ray.first_background(raster, lo.min(limit)) {
        // Perturb and continue from the first gap `k`: every sample before it
        // is part, so a search on [0, k] ends at once at k − 1.
        Some(k) => Opposite::Contact(ray.at(k - 1)),
        None if lo > limit => Opposite::BeyondLimit(ray.at(lo)),
        None => Opposite::Contact(ray.at(lo)),
    }
}

/// The boundary pixel to use as contact for the last part sample `q` of a
/// line with direction `d` through `p1`: `q` itself when it is boundary,
/// otherwise (a diagonal step can leave the part from an interior pixel past a
/// 4-connected boundary) the 8-neighbour boundary pixel nearest the line.
pub(crate) fn snap_to_boundary(
    raster: &Raster<'_>,
    p1: (i32, i32),
    d: (f64, f64),
    q: (i32, i32),
) -> Option<(i32, i32)> {
    if raster.is_boundary(q.0, q.1) {
        return Some(q);
    }
    let off_line = |c: (i32, i32)| {
        let (rx, ry) = (f64::from(c.0 - p1.0), f64::from(c.1 - p1.1));
        (rx * d.1 - ry * d.0).abs()
    };
    let mut best: Option<((i32, i32), f64)> = None;
    for dy in -1..=1 {
        for dx in -1..=1 {
            let c = (q.0 + dx, q.1 + dy);
            if (dx, dy) != (0, 0) && raster.is_boundary(c.0, c.1) {
                let e = off_line(c);
                if best.is_none_or(|(_, b)| e < b) {
                    best = Some((c, e));
                }
            }
        }
    }
    best.map(|(c, _)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma};
    use proptest::prelude::*;
    use vgr_vision::BoundaryImage;

    /// The independent reference: walk the same samples one by one.
    fn walk(raster: &Raster<'_>, p1: (i32, i32), d: (f64, f64)) -> (i32, i32) {
        let ray = Ray::new(p1, d);
        let mut k = 1;
        loop {
            let q = ray.at(k);
            if !raster.is_part(q.0, q.1) {
                return ray.at(k - 1);
            }
            k += 1;
        }
    }

    #[test]
    fn ray_samples_are_the_nearest_pixels_and_8_connected() {
        for i in 0..64 {
            let a = f64::from(i) / 64.0 * std::f64::consts::TAU;
            let d = (a.cos(), a.sin());
            let ray = Ray::new((3, -2), d);
            let mut prev = ray.at(0);
            assert_eq!(prev, (3, -2));
            for k in 1..300 {
                let q = ray.at(k);
                let (x, y) = (3.0 + f64::from(k) * d.0, -2.0 + f64::from(k) * d.1);
                // The direction is quantised to 2^-16: k steps drift k/2^17.
                let slack = 0.5 + f64::from(k) / 131072.0 + 1e-9;
                assert!((f64::from(q.0) - x).abs() <= slack, "{q:?} {x}");
                assert!((f64::from(q.1) - y).abs() <= slack, "{q:?} {y}");
                assert!((q.0 - prev.0).abs() <= 1 && (q.1 - prev.1).abs() <= 1);
                prev = q;
            }
        }
    }

    fn blobs_image(w: u32, h: u32, rects: &[(u32, u32, u32, u32)]) -> BoundaryImage {
        let mut img = GrayImage::new(w, h);
        for &(x0, y0, rw, rh) in rects {
            for y in y0..(y0 + rh).min(h) {
                for x in x0..(x0 + rw).min(w) {
                    img.put_pixel(x, y, Luma([255]));
                }
            }
        }
        BoundaryImage::from_encoded(img)
    }

    #[test]
    fn concave_gap_stops_at_the_first_exit() {
        // Two bars with a 3-px gap: from the left edge of the first bar the
        // valid contact is the first bar's right edge, not the second bar's.
        let img = blobs_image(60, 20, &[(5, 2, 10, 16), (18, 2, 30, 16)]);
        let r = Raster::new(&img);
        assert_eq!(
            find_opposite(&r, (5, 10), (1.0, 0.0), 100),
            Opposite::Contact((14, 10))
        );
        // With the bars touching, the contact is the far edge.
        let img = blobs_image(60, 20, &[(5, 2, 10, 16), (15, 2, 30, 16)]);
        let r = Raster::new(&img);
        assert_eq!(
            find_opposite(&r, (5, 10), (1.0, 0.0), 100),
            Opposite::Contact((44, 10))
        );
        assert!(matches!(
            find_opposite(&r, (5, 10), (1.0, 0.0), 20),
            Opposite::BeyondLimit(_)
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn binary_search_equals_the_pixel_walk(
            rects in prop::collection::vec((0u32..70, 0u32..50, 1u32..30, 1u32..30), 1..8),
            start in 0usize..1000,
            angle in 0.0f64..std::f64::consts::TAU,
        ) {
            let img = blobs_image(80, 60, &rects);
            let r = Raster::new(&img);
            // Start on some part pixel.
            let parts: Vec<(i32, i32)> = (0..60)
                .flat_map(|y| (0..80).map(move |x| (x, y)))
                .filter(|&(x, y)| r.is_part(x, y))
                .collect();
            let p1 = parts[start % parts.len()];
            let d = (angle.cos(), angle.sin());
            let expected = walk(&r, p1, d);
            prop_assert_eq!(find_opposite(&r, p1, d, 1000), Opposite::Contact(expected));
        }
    }

    #[test]
    fn inward_normal_points_into_the_part() {
        let img = blobs_image(40, 40, &[(10, 10, 20, 20)]);
        let r = Raster::new(&img);
        // Top edge (normal orientation π/2): into the part is +v.
        let up = (0.0, 1.0);
        let d = inward_normal(&r, (20, 10), up).expect("side");
        assert!(d.1 > 0.99);
        // Right edge (orientation 0): into the part is −u.
        let d = inward_normal(&r, (29, 20), (1.0, 0.0)).expect("side");
        assert!(d.0 < -0.99);
        // A one-pixel-thick line seen along its normal: both sides background.
        let img = blobs_image(40, 40, &[(10, 20, 20, 1)]);
        let r = Raster::new(&img);
        assert_eq!(inward_normal(&r, (20, 20), up), None);
    }
}
