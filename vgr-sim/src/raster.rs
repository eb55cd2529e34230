//! Anti-aliased polygon coverage by scanline fill.
//!
//! Every pixel row inside the polygons' bounding box is cut by
//! [`SUBSAMPLES`] sub-scanlines; on each, the spans inside the polygons
//! (non-zero winding, so a set of consistently oriented polygons fills their
//! union and reversed ones cut holes) add their exact horizontal overlap with
//! each pixel. Pixel `(i, j)` covers `[i − ½, i + ½] × [j − ½, j + ½]`
//! (the kinematics crate puts the origin at the top-left pixel's centre).

/// Sub-scanlines per pixel row.
pub(crate) const SUBSAMPLES: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Edge {
    x0: f32,
    y0: f32,
    y1: f32,
    slope: f32,
    winding: i32,
}

/// Coverage in [0, 1] over a rectangle of the image.
#[derive(Debug, Default)]
pub(crate) struct Coverage {
    pub x0: usize,
    pub y0: usize,
    pub w: usize,
    pub h: usize,
    pub data: Vec<f32>,
}

impl Coverage {
    /// Coverage at absolute pixel `(x, y)`, 0 outside the rectangle.
    pub fn at(&self, x: usize, y: usize) -> f32 {
        if x < self.x0 || y < self.y0 || x >= self.x0 + self.w || y >= self.y0 + self.h {
            0.0
        } else {
            self.data[(y - self.y0) * self.w + (x - self.x0)]
        }
    }
}

/// A reusable rasteriser: collects polygons, then fills them into a coverage.
#[derive(Debug)]
pub(crate) struct Rasterizer {
    edges: Vec<Edge>,
    active: Vec<usize>,
    crossings: Vec<(f32, i32)>,
    acc: Vec<f32>,
    diff: Vec<f32>,
    bbox: [f32; 4],
}

impl Default for Rasterizer {
    fn default() -> Self {
        Rasterizer {
            edges: Vec::new(),
            active: Vec::new(),
            crossings: Vec::new(),
            acc: Vec::new(),
            diff: Vec::new(),
            bbox: [f32::MAX, f32::MAX, f32::MIN, f32::MIN],
        }
    }
}

fn signed_area(p: &[[f32; 2]]) -> f32 {
    let n = p.len();
    let mut a = 0.0;
    for i in 0..n {
        let (u, v) = (p[i], p[(i + 1) % n]);
        a += u[0] * v[1] - v[0] * u[1];
    }
    0.5 * a
}

impl Rasterizer {
    /// Forgets the collected polygons.
    pub fn clear(&mut self) {
        self.edges.clear();
        self.bbox = [f32::MAX, f32::MAX, f32::MIN, f32::MIN];
    }

    /// Adds a polygon, oriented so that it adds (`solid = true`) or removes
    /// (`false`) coverage regardless of its vertex order. Degenerate and
    /// non-finite polygons are skipped.
    pub fn add(&mut self, poly: &[[f32; 2]], solid: bool) {
        if poly.len() < 3 || poly.iter().any(|p| !p[0].is_finite() || !p[1].is_finite()) {
            return;
        }
        let area = signed_area(poly);
        if area.abs() < 1e-6 {
            return;
        }
        let sign = if (area > 0.0) == solid { 1 } else { -1 };
        let n = poly.len();
        for i in 0..n {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            if a[1] == b[1] {
                continue;
            }
            let (top, bottom, winding) = if a[1] < b[1] {
                (a, b, sign)
            } else {
                (b, a, -sign)
            };
            self.edges.push(Edge {
                x0: top[0],
                y0: top[1],
                y1: bottom[1],
                slope: (bottom[0] - top[0]) / (bottom[1] - top[1]),
                winding,
            });
            self.bbox[0] = self.bbox[0].min(a[0].min(b[0]));
            self.bbox[1] = self.bbox[1].min(top[1]);
            self.bbox[2] = self.bbox[2].max(a[0].max(b[0]));
            self.bbox[3] = self.bbox[3].max(bottom[1]);
        }
    }

    /// Fills the collected polygons into `out` for an image of `width` ×
    /// `height` pixels, then clears the polygons.
    pub fn fill(&mut self, width: usize, height: usize, out: &mut Coverage) {
        out.w = 0;
        out.h = 0;
        if self.edges.is_empty() || width == 0 || height == 0 {
            self.clear();
            return;
        }
        let clamp = |v: f32, hi: usize| v.max(0.0).min(hi as f32) as usize;
        // Pixel i spans [i − ½, i + ½]: shift by ½ to index by floor.
        let x0 = clamp((self.bbox[0] + 0.5).floor(), width);
        let x1 = clamp((self.bbox[2] + 0.5).floor() + 1.0, width);
        let y0 = clamp((self.bbox[1] + 0.5).floor(), height);
        let y1 = clamp((self.bbox[3] + 0.5).floor() + 1.0, height);
        if x1 <= x0 || y1 <= y0 {
            self.clear();
            return;
        }
        let (w, h) = (x1 - x0, y1 - y0);
        out.x0 = x0;
        out.y0 = y0;
        out.w = w;
        out.h = h;
        out.data.clear();
        out.data.resize(w * h, 0.0);
        self.edges.sort_by(|a, b| a.y0.total_cmp(&b.y0));
        self.active.clear();
        self.acc.clear();
        self.acc.resize(w + 2, 0.0);
        self.diff.clear();
        self.diff.resize(w + 2, 0.0);
        let weight = 1.0 / SUBSAMPLES as f32;
        let xoff = x0 as f32 - 0.5;
        let mut next = 0;
        for row in 0..h {
            let py = (y0 + row) as f32;
            for k in 0..SUBSAMPLES {
                let y = py - 0.5 + (k as f32 + 0.5) * weight;
                while next < self.edges.len() && self.edges[next].y0 <= y {
                    self.active.push(next);
                    next += 1;
                }
                let edges = &self.edges;
                self.active.retain(|&e| edges[e].y1 > y);
                self.crossings.clear();
                for &e in &self.active {
                    let edge = &edges[e];
                    if edge.y0 <= y {
                        self.crossings
                            .push((edge.x0 + (y - edge.y0) * edge.slope, edge.winding));
                    }
                }
                self.crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut winding = 0;
                let mut start = 0.0f32;
                for &(x, dw) in &self.crossings {
                    let was = winding != 0;
                    winding += dw;
                    let now = winding != 0;
                    if !was && now {
                        start = x;
                    } else if was && !now {
                        span(
                            &mut self.acc,
                            &mut self.diff,
                            start - xoff,
                            x - xoff,
                            w,
                            weight,
                        );
                    }
                }
            }
            // Resolve this row: running sum of the full-pixel runs plus the
            // fractional ends.
            let dst = &mut out.data[row * w..(row + 1) * w];
            let mut run = 0.0f32;
            for (i, d) in dst.iter_mut().enumerate() {
                run += self.diff[i];
                *d = (run + self.acc[i]).clamp(0.0, 1.0);
            }
            self.acc.iter_mut().for_each(|v| *v = 0.0);
            self.diff.iter_mut().for_each(|v| *v = 0.0);
        }
        self.clear();
    }
}

/// Adds the span `[a, b)` (bbox-local coordinates where pixel `i` covers
/// `[i, i + 1)`) with `weight` to the row accumulators.
fn span(acc: &mut [f32], diff: &mut [f32], a: f32, b: f32, w: usize, weight: f32) {
    let wf = w as f32;
    let (a, b) = (a.clamp(0.0, wf), b.clamp(0.0, wf));
    if b <= a {
        return;
    }
    let ia = a as usize;
    let ib = b as usize;
    if ia == ib {
        acc[ia] += (b - a) * weight;
        return;
    }
    acc[ia] += (ia as f32 + 1.0 - a) * weight;
    diff[ia + 1] += weight;
    diff[ib] -= weight;
    if ib < w {
        acc[ib] += (b - ib as f32) * weight;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(c: &Coverage) -> f64 {
        c.data.iter().map(|&v| f64::from(v)).sum()
    }

    #[test]
    fn a_square_covers_its_area_exactly() {
        let mut r = Rasterizer::default();
        r.clear();
        let sq = [
            [10.25, 10.25],
            [30.25, 10.25],
            [30.25, 30.25],
            [10.25, 30.25],
        ];
        r.add(&sq, true);
        let mut c = Coverage::default();
        r.fill(64, 64, &mut c);
        assert!((total(&c) - 400.0).abs() < 1e-3, "{}", total(&c));
        // Interior pixel fully covered, corner pixel (10, 10) covers [9.5, 10.5]²
        // ∩ [10.25, ..] = 0.25 × 0.25.
        assert!((c.at(20, 20) - 1.0).abs() < 1e-6);
        assert!((c.at(10, 10) - 0.0625).abs() < 1e-6, "{}", c.at(10, 10));
    }

    #[test]
    fn overlapping_polygons_fill_their_union_and_reversed_ones_cut_holes() {
        let mut r = Rasterizer::default();
        r.clear();
        let a = [[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]];
        let b = [[10.0, 0.0], [30.0, 0.0], [30.0, 20.0], [10.0, 20.0]];
        r.add(&a, true);
        let mut b_rev = b;
        b_rev.reverse();
        r.add(&b_rev, true);
        let mut c = Coverage::default();
        r.fill(64, 64, &mut c);
        assert!((total(&c) - 600.0).abs() < 1e-3);
        r.add(&a, true);
        r.add(&[[5.0, 5.0], [15.0, 5.0], [15.0, 15.0], [5.0, 15.0]], false);
        r.fill(64, 64, &mut c);
        assert!((total(&c) - 300.0).abs() < 1e-3);
    }

    #[test]
    fn a_triangle_clipped_by_the_image_keeps_only_its_inside_part() {
        let mut r = Rasterizer::default();
        r.clear();
        r.add(&[[-10.0, -0.5], [9.5, -0.5], [-10.0, 19.0]], true);
        let mut c = Coverage::default();
        r.fill(100, 100, &mut c);
        // Inside [-0.5, ∞)²: a right triangle with legs 10 → area 50.
        assert!((total(&c) - 50.0).abs() < 0.2, "{}", total(&c));
    }
}
