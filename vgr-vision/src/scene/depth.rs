//! The depth background model: the table's surface, and what stands above
//! it.
//!
//! Two surfaces: a plane in (u, v, depth) fitted by RANSAC over a fixed grid
//! of sampled pixels (exact for a flat table seen straight down), and a local
//! background (a robust quadratic trend plus a gray-level closing, see
//! `LocalSurface`). A flat board seen at an angle by a real RGB-D camera is
//! not a plane in (u, v, depth) (its rows dip toward the image centre, and a
//! wall may stand behind it), which the local background follows.

use super::input::{DepthImage, valid_depth};

/// Which surface models the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DepthSurface {
    /// The plane when it explains at least 70 % of the valid depth pixels
    /// within [`DepthModel::plane_tolerance`], the local background otherwise.
    #[default]
    Auto,
    /// Always the RANSAC plane.
    Plane,
    /// Always the local background.
    Local,
}

/// Parameters of the depth model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct DepthModel {
    /// The surface model.
    pub surface: DepthSurface,
    /// A pixel at least this much nearer the camera than the table surface
    /// is part, m (default 0.012: above depth-camera noise of a few mm at
    /// 1 m; parts thinner than this must be found by colour).
    pub min_height: f64,
    /// Inlier band of the plane fit, m (default 0.006).
    pub plane_tolerance: f64,
    /// Half-side of the local background's closing, px (default 64): parts
    /// narrower than twice this (128 px) stand out whole; wider ones only
    /// near their edges (hole filling then closes them).
    pub local_radius: u32,
    /// How many times the local background's quadratic trend is refitted
    /// without the pixels far from it (default 3).
    pub refinements: u32,
}

impl Default for DepthModel {
    fn default() -> Self {
        Self {
            surface: DepthSurface::Auto,
            min_height: 0.012,
            plane_tolerance: 0.006,
            local_radius: 64,
            refinements: 3,
        }
    }
}

/// The depth foreground: 1 part, 0 table, 2 no depth. Also says which
/// surface was used.
pub(crate) fn foreground(depth: &DepthImage, model: &DepthModel) -> (Vec<u8>, DepthSurface) {
    let surface = match model.surface {
        DepthSurface::Local => DepthSurface::Local,
        wanted => match fit_plane(depth, model.plane_tolerance) {
            Some((plane, inliers)) if wanted == DepthSurface::Plane || inliers >= 0.7 => {
                return (
                    classify(depth, model, |x, y| plane.at(x, y)),
                    DepthSurface::Plane,
                );
            }
            _ if wanted == DepthSurface::Plane => {
                // No plane could be fitted (too few valid pixels): nothing stands out.
                return (classify(depth, model, |_, _| f64::NAN), DepthSurface::Plane);
            }
            _ => DepthSurface::Local,
        },
    };
    let local = LocalSurface::new(depth, model);
    (classify(depth, model, |x, y| local.at(x, y)), surface)
}

fn classify(depth: &DepthImage, model: &DepthModel, surface: impl Fn(u32, u32) -> f64) -> Vec<u8> {
    let (w, _) = depth.dimensions();
    depth
        .as_raw()
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            if !valid_depth(d) {
                return 2;
            }
            let (x, y) = (i as u32 % w, i as u32 / w);
            u8::from(surface(x, y) - f64::from(d) > model.min_height)
        })
        .collect()
}

/// `depth = a·x + b·y + c`.
#[derive(Debug, Clone, Copy)]
struct Plane {
    a: f64,
    b: f64,
    c: f64,
}

impl Plane {
    fn at(&self, x: u32, y: u32) -> f64 {
        self.a * f64::from(x) + self.b * f64::from(y) + self.c
    }

    fn through(p: [(f64, f64, f64); 3]) -> Option<Plane> {
        let [(x0, y0, z0), (x1, y1, z1), (x2, y2, z2)] = p;
        let (ux, uy, uz) = (x1 - x0, y1 - y0, z1 - z0);
        let (vx, vy, vz) = (x2 - x0, y2 - y0, z2 - z0);
        // Normal n = u × v; the plane is n·(p − p0) = 0, solved for z.
        let (nx, ny, nz) = (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx);
        if nz.abs() < 1e-9 {
            return None;
        }
        let (a, b) = (-nx / nz, -ny / nz);
        Some(Plane {
            a,
            b,
            c: z0 - a * x0 - b * y0,
        })
    }
}

/// RANSAC over a grid of about 4 000 sampled pixels, 128 hypotheses drawn
/// by a fixed-seed generator (deterministic); the best plane is refined by
/// least squares on its inliers. Returns it with its inlier fraction.
fn fit_plane(depth: &DepthImage, tolerance: f64) -> Option<(Plane, f64)> {
    let (w, h) = depth.dimensions();
    let step = ((f64::from(w) * f64::from(h) / 4000.0).sqrt().floor() as u32).max(1);
    let points: Vec<(f64, f64, f64)> = (0..h)
        .step_by(step as usize)
        .flat_map(|y| (0..w).step_by(step as usize).map(move |x| (x, y)))
        .filter_map(|(x, y)| {
            let d = depth.get_pixel(x, y)[0];
            valid_depth(d).then(|| (f64::from(x), f64::from(y), f64::from(d)))
        })
        .collect();
    if points.len() < 3 {
        return None;
    }
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = |n: usize| {
        // SplitMix64: a fixed, dependency-free stream.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % n as u64) as usize
    };
    let inliers_of = |p: &Plane| {
        points
            .iter()
            .filter(|&&(x, y, z)| (p.a * x + p.b * y + p.c - z).abs() <= tolerance)
            .count()
    };
    let mut best: Option<(Plane, usize)> = None;
    for _ in 0..128 {
        let sample = [
            points[next(points.len())],
            points[next(points.len())],
            points[next(points.len())],
        ];
        let Some(plane) = Plane::through(sample) else {
            continue;
        };
        let n = inliers_of(&plane);
        if best.is_none_or(|(_, m)| n > m) {
            best = Some((plane, n));
        }
    }
    let (plane, _) = best?;
    let refined = least_squares(
        points
            .iter()
            .copied()
            .filter(|&(x, y, z)| (plane.a * x + plane.b * y + plane.c - z).abs() <= tolerance),
    )
    .unwrap_or(plane);
    let n = inliers_of(&refined);
    Some((refined, n as f64 / points.len() as f64))
}

/// The least-squares plane through the points (normal equations, centred).
fn least_squares(points: impl Iterator<Item = (f64, f64, f64)> + Clone) -> Option<Plane> {
    let n = points.clone().count() as f64;
    if n < 3.0 {
        return None;
    }
    let (mx, my, mz) = points
        .clone()
        .fold((0.0, 0.0, 0.0), |(a, b, c), (x, y, z)| {
            (a + x, b + y, c + z)
        });
    let (mx, my, mz) = (mx / n, my / n, mz / n);
    let (mut sxx, mut sxy, mut syy, mut sxz, mut syz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (x, y, z) in points {
        let (dx, dy, dz) = (x - mx, y - my, z - mz);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
        sxz += dx * dz;
        syz += dy * dz;
    }
    let det = sxx * syy - sxy * sxy;
    if det.abs() < 1e-12 {
        return None;
    }
    let a = (sxz * syy - syz * sxy) / det;
    let b = (syz * sxx - sxz * sxy) / det;
    Some(Plane {
        a,
        b,
        c: mz - a * mx - b * my,
    })
}

/// Block size of the local background, px.
const BLOCK: u32 = 4;

/// The local background: a robust quadratic trend in (u, v) for the
/// camera's view of the table (slope and the dip toward the image centre),
/// plus a gray-level closing of what is left, on 4 × 4 px blocks. The
/// closing (a max filter, then a min filter, over a square of half-side
/// `local_radius`) fills every dip toward the camera narrower than the
/// square — the parts — and keeps steps and wide slopes (the board's edge, a
/// wall behind it) where they are, which a moving mean would smear into
/// false parts. The trend comes first so that the truncated windows at the
/// image border see a nearly level residual.
struct LocalSurface {
    cols: u32,
    rows: u32,
    trend: Quadratic,
    /// Closed residual at each block centre; NaN where no depth is known.
    grid: Vec<f64>,
}

impl LocalSurface {
    fn new(depth: &DepthImage, model: &DepthModel) -> Self {
        let (w, h) = depth.dimensions();
        let trend = Quadratic::fit(depth, model.refinements);
        let (cols, rows) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
        let cells = (cols * rows) as usize;
        let mut sum = vec![0.0f64; cells];
        let mut count = vec![0u32; cells];
        for (i, &d) in depth.as_raw().iter().enumerate() {
            if valid_depth(d) {
                let (x, y) = (i as u32 % w, i as u32 / w);
                let cell = ((y / BLOCK) * cols + x / BLOCK) as usize;
                sum[cell] += f64::from(d) - trend.at(f64::from(x), f64::from(y));
                count[cell] += 1;
            }
        }
        let residual: Vec<f64> = sum
            .iter()
            .zip(&count)
            .map(|(&s, &n)| if n > 0 { s / f64::from(n) } else { f64::NAN })
            .collect();
        let radius = model.local_radius.div_ceil(BLOCK).max(1) as usize;
        let dilated = filter(&residual, cols as usize, rows as usize, radius, f64::max);
        let grid = filter(&dilated, cols as usize, rows as usize, radius, f64::min);
        Self {
            cols,
            rows,
            trend,
            grid,
        }
    }

    /// The surface at pixel (x, y): the trend plus the closed residual,
    /// bilinear between block centres.
    fn at(&self, x: u32, y: u32) -> f64 {
        let half = f64::from(BLOCK) / 2.0;
        let gx =
            ((f64::from(x) + 0.5 - half) / f64::from(BLOCK)).clamp(0.0, f64::from(self.cols - 1));
        let gy =
            ((f64::from(y) + 0.5 - half) / f64::from(BLOCK)).clamp(0.0, f64::from(self.rows - 1));
        let (x0, y0) = (gx.floor() as u32, gy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.cols - 1), (y0 + 1).min(self.rows - 1));
        let (fx, fy) = (gx - f64::from(x0), gy - f64::from(y0));
        let g = |cx: u32, cy: u32| self.grid[(cy * self.cols + cx) as usize];
        let top = g(x0, y0) * (1.0 - fx) + g(x1, y0) * fx;
        let bottom = g(x0, y1) * (1.0 - fx) + g(x1, y1) * fx;
        self.trend.at(f64::from(x), f64::from(y)) + top * (1.0 - fy) + bottom * fy
    }
}

/// A separable max or min filter over a square of half-side `radius` cells;
/// NaN cells are ignored (a cell whose window is all NaN stays NaN).
fn filter(
    grid: &[f64],
    cols: usize,
    rows: usize,
    radius: usize,
    pick: fn(f64, f64) -> f64,
) -> Vec<f64> {
    let reduce = |values: &mut dyn Iterator<Item = f64>| {
        values
            .filter(|v| v.is_finite())
            .reduce(pick)
            .unwrap_or(f64::NAN)
    };
    let mut across = vec![f64::NAN; grid.len()];
    for r in 0..rows {
        let row = &grid[r * cols..(r + 1) * cols];
        for c in 0..cols {
            let (a, b) = (c.saturating_sub(radius), (c + radius).min(cols - 1));
            across[r * cols + c] = reduce(&mut row[a..=b].iter().copied());
        }
    }
    let mut out = vec![f64::NAN; grid.len()];
    for c in 0..cols {
        for r in 0..rows {
            let (a, b) = (r.saturating_sub(radius), (r + radius).min(rows - 1));
            out[r * cols + c] = reduce(&mut (a..=b).map(|k| across[k * cols + c]));
        }
    }
    out
}

/// `z = c0 + c1·x + c2·y + c3·x² + c4·x·y + c5·y²` in normalised
/// coordinates.
#[derive(Debug, Clone, Copy)]
struct Quadratic {
    c: [f64; 6],
    scale: f64,
}

impl Quadratic {
    fn terms(&self, x: f64, y: f64) -> [f64; 6] {
        let (x, y) = (x * self.scale, y * self.scale);
        [1.0, x, y, x * x, x * y, y * y]
    }

    fn at(&self, x: f64, y: f64) -> f64 {
        self.terms(x, y)
            .iter()
            .zip(&self.c)
            .map(|(t, c)| t * c)
            .sum()
    }

    /// Least squares over about 4 000 sampled pixels, then `rounds` times
    /// again over those nearer than 2.5 median absolute residuals (parts and
    /// steps drop out). A level plane at the median depth when the fit is
    /// singular.
    fn fit(depth: &DepthImage, rounds: u32) -> Quadratic {
        let (w, h) = depth.dimensions();
        let step = ((f64::from(w) * f64::from(h) / 4000.0).sqrt().floor() as usize).max(1);
        let scale = 1.0 / f64::from(w.max(h));
        let points: Vec<(f64, f64, f64)> = (0..h as usize)
            .step_by(step)
            .flat_map(|y| (0..w as usize).step_by(step).map(move |x| (x, y)))
            .filter_map(|(x, y)| {
                let d = depth.get_pixel(x as u32, y as u32)[0];
                valid_depth(d).then(|| (x as f64, y as f64, f64::from(d)))
            })
            .collect();
        let mut zs: Vec<f64> = points.iter().map(|p| p.2).collect();
        let median = if zs.is_empty() {
            0.0
        } else {
            let mid = zs.len() / 2;
            *zs.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let mut model = Quadratic {
            c: [median, 0.0, 0.0, 0.0, 0.0, 0.0],
            scale,
        };
        let mut keep = vec![true; points.len()];
        for round in 0..=rounds {
            if round > 0 {
                let mut residuals: Vec<f64> = points
                    .iter()
                    .map(|&(x, y, z)| (z - model.at(x, y)).abs())
                    .collect();
                let limit = if residuals.is_empty() {
                    0.0
                } else {
                    let mid = residuals.len() / 2;
                    2.5 * *residuals.select_nth_unstable_by(mid, f64::total_cmp).1
                };
                for (k, &(x, y, z)) in keep.iter_mut().zip(&points) {
                    *k = (z - model.at(x, y)).abs() <= limit.max(1e-4);
                }
            }
            let mut a = [[0.0f64; 6]; 6];
            let mut b = [0.0f64; 6];
            for (&(x, y, z), _) in points.iter().zip(&keep).filter(|(_, k)| **k) {
                let t = model.terms(x, y);
                for i in 0..6 {
                    b[i] += t[i] * z;
                    for j in 0..6 {
                        a[i][j] += t[i] * t[j];
                    }
                }
            }
            match solve6(a, b) {
                Some(c) => model.c = c,
                None => break,
            }
        }
        model
    }
}

/// Gaussian elimination with partial pivoting; `None` when singular.
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for col in 0..6 {
        let pivot = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..6 {
            let f = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (cell, &p) in a[row].iter_mut().zip(&pivot_row).skip(col) {
                *cell -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0f64; 6];
    for row in (0..6).rev() {
        let s: f64 = (row + 1..6).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
