//! Planar outlines: a part's top-view shape as a polygon with holes, in mm.

use crate::error::SimError;

/// A 2-D point or vector, mm.
pub type P2 = [f64; 2];

/// A part's top-view shape: one outer contour and any number of holes, all
/// simple polygons (curves as dense polygons), mm, in the part's own frame.
///
/// After [`Outline::new`] the outer contour runs counter-clockwise and every
/// hole clockwise, so the material is always on the left of an edge and the
/// outward normal of edge `a → b` is `(b − a)` turned clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    outer: Vec<P2>,
    holes: Vec<Vec<P2>>,
}

fn signed_area(ring: &[P2]) -> f64 {
    let n = ring.len();
    let mut a = 0.0;
    for i in 0..n {
        let p = ring[i];
        let q = ring[(i + 1) % n];
        a += p[0] * q[1] - q[0] * p[1];
    }
    0.5 * a
}

/// Area-weighted centroid sum of a ring: (Σ (x_i + x_{i+1}) c_i, Σ (y_i + y_{i+1}) c_i) / 6.
fn centroid_moment(ring: &[P2]) -> P2 {
    let n = ring.len();
    let (mut mx, mut my) = (0.0, 0.0);
    for i in 0..n {
        let p = ring[i];
        let q = ring[(i + 1) % n];
        let c = p[0] * q[1] - q[0] * p[1];
        mx += (p[0] + q[0]) * c;
        my += (p[1] + q[1]) * c;
    }
    [mx / 6.0, my / 6.0]
}

/// Length of a closed ring, mm.
fn ring_length(ring: &[P2]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (p, q) = (ring[i], ring[(i + 1) % n]);
            (q[0] - p[0]).hypot(q[1] - p[1])
        })
        .sum()
}

fn orient(p: P2, q: P2, r: P2) -> f64 {
    (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
}

/// Proper or touching intersection of segments `ab` and `cd`.
fn segments_intersect(a: P2, b: P2, c: P2, d: P2) -> bool {
    let d1 = orient(c, d, a);
    let d2 = orient(c, d, b);
    let d3 = orient(a, b, c);
    let d4 = orient(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: P2, q: P2, r: P2, o: f64| {
        o == 0.0
            && r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Even-odd point in ring.
pub(crate) fn point_in_ring(ring: &[P2], p: P2) -> bool {
    let n = ring.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (ring[i], ring[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

fn clean_ring(name: &str, ring: &[P2]) -> Result<Vec<P2>, SimError> {
    let mut out: Vec<P2> = Vec::with_capacity(ring.len());
    for (i, p) in ring.iter().enumerate() {
        if !p[0].is_finite() || !p[1].is_finite() {
            return Err(SimError::InvalidOutline(format!(
                "{name} vertex {i} is not finite ({}, {})",
                p[0], p[1]
            )));
        }
        if out.last() != Some(p) {
            out.push(*p);
        }
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    if out.len() < 3 {
        return Err(SimError::InvalidOutline(format!(
            "{name} has {} distinct vertices, needs at least 3",
            out.len()
        )));
    }
    let area = signed_area(&out).abs();
    let extent = out
        .iter()
        .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
    if area <= 1e-9 * (1.0 + extent * extent) {
        return Err(SimError::InvalidOutline(format!(
            "{name} encloses no area (degenerate)"
        )));
    }
    Ok(out)
}

fn ring_self_intersects(ring: &[P2]) -> bool {
    let n = ring.len();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        for j in (i + 1)..n {
            // Adjacent edges share a vertex; skip them.
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (c, d) = (ring[j], ring[(j + 1) % n]);
            if segments_intersect(a, b, c, d) {
                return true;
            }
        }
    }
    false
}

fn rings_intersect(r: &[P2], s: &[P2]) -> bool {
    let (n, m) = (r.len(), s.len());
    (0..n).any(|i| {
        let (a, b) = (r[i], r[(i + 1) % n]);
        (0..m).any(|j| segments_intersect(a, b, s[j], s[(j + 1) % m]))
    })
}

impl Outline {
    /// Builds an outline from an outer contour and holes (any orientation;
    /// a closing vertex equal to the first is allowed).
    ///
    /// Errors with [`SimError::InvalidOutline`] for fewer than three distinct
    /// vertices, non-finite coordinates, zero area, self-intersecting
    /// contours, holes outside the outer contour or touching it or each other,
    /// and coordinates so large that the area or centroid overflows.
    pub fn new(outer: Vec<P2>, holes: Vec<Vec<P2>>) -> Result<Outline, SimError> {
        let mut outer = clean_ring("outer contour", &outer)?;
        if ring_self_intersects(&outer) {
            return Err(SimError::InvalidOutline(
                "outer contour intersects itself".into(),
            ));
        }
        if signed_area(&outer) < 0.0 {
            outer.reverse();
        }
        let mut cleaned: Vec<Vec<P2>> = Vec::with_capacity(holes.len());
        for (k, hole) in holes.iter().enumerate() {
            let mut h = clean_ring("hole", hole)?;
            if ring_self_intersects(&h) {
                return Err(SimError::InvalidOutline(format!(
                    "hole {k} intersects itself"
                )));
            }
            if !h.iter().all(|p| point_in_ring(&outer, *p)) || rings_intersect(&outer, &h) {
                return Err(SimError::InvalidOutline(format!(
                    "hole {k} is not strictly inside the outer contour"
                )));
            }
            if cleaned.iter().any(|o| {
                rings_intersect(o, &h) || point_in_ring(o, h[0]) || point_in_ring(&h, o[0])
            }) {
                return Err(SimError::InvalidOutline(format!(
                    "hole {k} overlaps another hole"
                )));
            }
            if signed_area(&h) > 0.0 {
                h.reverse();
            }
            cleaned.push(h);
        }
        let outline = Outline {
            outer,
            holes: cleaned,
        };
        // Coordinates near 1e154 pass the checks above but overflow the
        // area, centroid or compactness sums to ∞ (and then NaN vertices
        // after centring): refuse them here, where the numbers are made.
        let c = outline.centroid();
        if !(outline.area().is_finite()
            && c[0].is_finite()
            && c[1].is_finite()
            && outline.compactness().is_finite())
        {
            return Err(SimError::InvalidOutline(
                "coordinates too large: area or centroid overflows".into(),
            ));
        }
        Ok(outline)
    }

    /// A simple polygon without holes.
    pub fn polygon(vertices: Vec<P2>) -> Result<Outline, SimError> {
        Outline::new(vertices, Vec::new())
    }

    /// The outer contour, counter-clockwise.
    pub fn outer(&self) -> &[P2] {
        &self.outer
    }

    /// The holes, each clockwise.
    pub fn holes(&self) -> &[Vec<P2>] {
        &self.holes
    }

    /// All contours: the outer one first, then the holes.
    pub fn contours(&self) -> impl Iterator<Item = &[P2]> {
        std::iter::once(self.outer.as_slice()).chain(self.holes.iter().map(|h| h.as_slice()))
    }

    /// Enclosed area (outer minus holes), mm².
    pub fn area(&self) -> f64 {
        self.contours().map(signed_area).sum()
    }

    /// Total boundary length (outer plus holes), mm.
    pub fn perimeter(&self) -> f64 {
        self.contours().map(ring_length).sum()
    }

    /// Length of the outer contour only, mm (what a hole-filled blob's
    /// perimeter measures).
    pub fn outer_perimeter(&self) -> f64 {
        ring_length(&self.outer)
    }

    /// Compactness p²/(4πA) of the hole-filled outline (thesis Eq. 43; 1 for
    /// a circle): the quantity the sorting cell thresholds.
    pub fn compactness(&self) -> f64 {
        let p = self.outer_perimeter();
        p * p / (4.0 * std::f64::consts::PI * signed_area(&self.outer))
    }

    /// Area centroid of the region (holes subtracted), mm.
    pub fn centroid(&self) -> P2 {
        let a = self.area();
        let (mut mx, mut my) = (0.0, 0.0);
        for r in self.contours() {
            let m = centroid_moment(r);
            mx += m[0];
            my += m[1];
        }
        [mx / a, my / a]
    }

    /// The same outline translated so that its area centroid is the origin.
    pub fn centred(&self) -> Outline {
        let c = self.centroid();
        let shift = |r: &Vec<P2>| r.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
        Outline {
            outer: shift(&self.outer),
            holes: self.holes.iter().map(shift).collect(),
        }
    }

    /// Largest distance of a vertex from the origin, mm.
    pub fn radius(&self) -> f64 {
        self.outer
            .iter()
            .fold(0.0f64, |m, p| m.max(p[0].hypot(p[1])))
    }

    /// Axis-aligned extent `(width along x, depth along y)`, mm.
    pub fn extent(&self) -> (f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &self.outer {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        (x1 - x0, y1 - y0)
    }

    /// True when `p` (part frame) lies in the material (inside the outer
    /// contour and outside every hole).
    pub fn contains(&self, p: P2) -> bool {
        point_in_ring(&self.outer, p) && !self.holes.iter().any(|h| point_in_ring(h, p))
    }
}

/// A rigid planar transform: rotate by `theta`, then translate by `(x, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rigid2 {
    pub x: f64,
    pub y: f64,
    pub cos: f64,
    pub sin: f64,
}

impl Rigid2 {
    pub fn new(x: f64, y: f64, theta: f64) -> Rigid2 {
        Rigid2 {
            x,
            y,
            cos: theta.cos(),
            sin: theta.sin(),
        }
    }

    pub fn apply(&self, p: P2) -> P2 {
        [
            self.x + self.cos * p[0] - self.sin * p[1],
            self.y + self.sin * p[0] + self.cos * p[1],
        ]
    }

    pub fn inverse_apply(&self, p: P2) -> P2 {
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        ]
    }
}

/// The corners of a rectangle centred on `centre` with half sizes `half`
/// along the unit direction `d` and across it, counter-clockwise.
pub(crate) fn oriented_rect(centre: P2, d: P2, half: [f64; 2]) -> [P2; 4] {
    let e = [-d[1], d[0]];
    let corner = |sa: f64, sb: f64| {
        [
            centre[0] + sa * half[0] * d[0] + sb * half[1] * e[0],
            centre[1] + sa * half[0] * d[1] + sb * half[1] * e[1],
        ]
    };
    [
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    ]
}

/// A crossing of a line with a contour edge.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Crossing {
    /// Parameter along the line, mm.
    pub t: f64,
    /// Outward unit normal of the edge at the crossing (away from material).
    pub normal: P2,
}

/// Every crossing of the line `origin + t · dir` (unit `dir`) with the
/// contours of `outline` placed by `pose`.
pub(crate) fn line_crossings(
    outline: &Outline,
    pose: &Rigid2,
    origin: P2,
    dir: P2,
    out: &mut Vec<Crossing>,
) {
    // Work in the part frame: transform the line instead of every vertex.
    let o = pose.inverse_apply(origin);
    let d = [
        pose.cos * dir[0] + pose.sin * dir[1],
        -pose.sin * dir[0] + pose.cos * dir[1],
    ];
    for ring in outline.contours() {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let denom = d[0] * e[1] - d[1] * e[0];
            if denom.abs() < 1e-15 {
                continue;
            }
            let w = [a[0] - o[0], a[1] - o[1]];
            let t = (w[0] * e[1] - w[1] * e[0]) / denom;
            let s = (w[0] * d[1] - w[1] * d[0]) / denom;
            // Half-open in s so a line through a vertex counts it once.
            if (0.0..1.0).contains(&s) {
                let len = e[0].hypot(e[1]);
                let nl = [e[1] / len, -e[0] / len];
                // Back to world orientation.
                let normal = [
                    pose.cos * nl[0] - pose.sin * nl[1],
                    pose.sin * nl[0] + pose.cos * nl[1],
                ];
                out.push(Crossing { t, normal });
            }
        }
    }
}

/// True when the convex quadrilateral `rect` (world, 4 corners) overlaps the
/// material of `outline` placed by `pose`.
pub(crate) fn rect_overlaps(outline: &Outline, pose: &Rigid2, rect: &[P2; 4]) -> bool {
    let local: Vec<P2> = rect.iter().map(|p| pose.inverse_apply(*p)).collect();
    if local.iter().any(|p| outline.contains(*p)) {
        return true;
    }
    let inside_rect = |p: P2| {
        (0..4).all(|i| orient(local[i], local[(i + 1) % 4], p) >= 0.0)
            || (0..4).all(|i| orient(local[i], local[(i + 1) % 4], p) <= 0.0)
    };
    for ring in outline.contours() {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            if inside_rect(a) {
                return true;
            }
            if (0..4).any(|k| segments_intersect(a, b, local[k], local[(k + 1) % 4])) {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(s: f64) -> Vec<P2> {
        vec![[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]]
    }

    #[test]
    fn square_with_hole_has_known_area_and_centroid() {
        let hole = vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]];
        let o = Outline::new(square(4.0), vec![hole]).unwrap();
        assert!((o.area() - 15.0).abs() < 1e-12);
        // Centroid: (16·(2,2) − 1·(1.5,1.5)) / 15.
        let c = o.centroid();
        assert!((c[0] - (32.0 - 1.5) / 15.0).abs() < 1e-12);
        assert!((c[1] - (32.0 - 1.5) / 15.0).abs() < 1e-12);
        assert!(signed_area(o.outer()) > 0.0 && signed_area(&o.holes()[0]) < 0.0);
    }

    #[test]
    fn degenerate_outlines_are_refused() {
        assert!(Outline::polygon(vec![[0.0, 0.0], [1.0, 1.0]]).is_err());
        assert!(Outline::polygon(vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
        assert!(Outline::polygon(vec![[0.0, 0.0], [f64::NAN, 1.0], [2.0, 0.0]]).is_err());
        // A bow tie intersects itself.
        assert!(Outline::polygon(vec![[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]]).is_err());
        // A hole outside.
        let far = vec![[10.0, 10.0], [11.0, 10.0], [11.0, 11.0]];
        assert!(Outline::new(square(4.0), vec![far]).is_err());
    }

    #[test]
    fn circle_compactness_is_near_one_and_square_is_four_over_pi() {
        let n = 720;
        let circle: Vec<P2> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                [10.0 * a.cos(), 10.0 * a.sin()]
            })
            .collect();
        let c = Outline::polygon(circle).unwrap();
        assert!((c.compactness() - 1.0).abs() < 1e-4);
        let s = Outline::polygon(square(3.0)).unwrap();
        assert!((s.compactness() - 4.0 / std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn a_line_through_a_square_crosses_twice_with_outward_normals() {
        let o = Outline::polygon(square(2.0)).unwrap().centred();
        let mut out = Vec::new();
        line_crossings(
            &o,
            &Rigid2::new(5.0, 0.0, 0.0),
            [0.0, 0.0],
            [1.0, 0.0],
            &mut out,
        );
        out.sort_by(|a, b| a.t.total_cmp(&b.t));
        assert_eq!(out.len(), 2);
        assert!((out[0].t - 4.0).abs() < 1e-12 && (out[1].t - 6.0).abs() < 1e-12);
        assert!((out[0].normal[0] + 1.0).abs() < 1e-12);
        assert!((out[1].normal[0] - 1.0).abs() < 1e-12);
    }
}
