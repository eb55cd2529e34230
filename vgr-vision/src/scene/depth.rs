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
                let rows = |y: u32, out: &mut [f32]| {
                    for (x, o) in out.iter_mut().enumerate() {
                        *o = plane.at(x as u32, y) as f32;
                    }
                };
                return (classify(depth, model, rows), DepthSurface::Plane);
            }
            _ if wanted == DepthSurface::Plane => {
                // No plane could be fitted (too few valid pixels): nothing stands out.
                let rows = |_: u32, out: &mut [f32]| out.fill(f32::NAN);
                return (classify(depth, model, rows), DepthSurface::Plane);
            }
            _ => DepthSurface::Local,
        },
    };
    let local = LocalSurface::new(depth, model);
    let (w, _) = depth.dimensions();
    let columns = local.column_weights(w);
    let mut line = vec![0.0f32; local.cols as usize];
    let rows = |y: u32, out: &mut [f32]| {
        local.row_line(y, &mut line);
        for (o, &(x0, x1, f)) in out.iter_mut().zip(&columns) {
            *o = line[x0] * (1.0 - f) + line[x1] * f;
        }
    };
    (classify(depth, model, rows), surface)
}

/// Part (1), table (0) or no depth (2) for each pixel, with the surface
/// given row by row: `surface_row(y, out)` fills `out[x]` with the table's
/// depth under pixel (x, y).
fn classify(
    depth: &DepthImage,
    model: &DepthModel,
    mut surface_row: impl FnMut(u32, &mut [f32]),
) -> Vec<u8> {
    let (w, _) = depth.dimensions();
    let w = w.max(1) as usize;
    // f32 is ample: depths are metres to about 1e-7 m here.
    let mut surface = vec![0.0f32; w];
    let mut out = vec![0u8; depth.as_raw().len()];
    let min_height = model.min_height as f32;
    for (y, (row, out)) in depth
        .as_raw()
        .chunks_exact(w)
        .zip(out.chunks_exact_mut(w))
        .enumerate()
    {
        surface_row(y as u32, &mut surface);
        // Branch-free: a missing depth compares false and is marked 2.
        for ((o, &d), &s) in out.iter_mut().zip(row).zip(&surface) {
            let valid = valid_depth(d);
            let part = s - d > min_height;
            *o = u8::from(part & valid) | (u8::from(!valid) << 1);
        }
    }
    out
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

/// RANSAC over a grid of about 1 500 sampled pixels, 64 hypotheses drawn
/// by a fixed-seed generator (deterministic); the best plane is refined by
/// least squares on its inliers. Returns it with its inlier fraction.
fn fit_plane(depth: &DepthImage, tolerance: f64) -> Option<(Plane, f64)> {
    let (w, h) = depth.dimensions();
    let step = ((f64::from(w) * f64::from(h) / 1500.0).sqrt().floor() as u32).max(1);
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
    for _ in 0..64 {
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
    /// The trend plus the closed residual at each block centre; NaN where
    /// no depth is known nearby.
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
        for (y, row) in depth.as_raw().chunks_exact(w as usize).enumerate() {
            let base = (y as u32 / BLOCK * cols) as usize;
            // One read-modify-write per block of the row, not per pixel.
            for (c, block) in row.chunks(BLOCK as usize).enumerate() {
                let (mut s, mut n) = (0.0f32, 0u32);
                for &d in block {
                    let ok = valid_depth(d);
                    s += if ok { d } else { 0.0 };
                    n += u32::from(ok);
                }
                sum[base + c] += f64::from(s);
                count[base + c] += n;
            }
        }
        // The residual from the trend at each block centre (the trend's
        // curvature within a 4 px block is far below depth noise).
        let centre = |c: u32| f64::from(c * BLOCK) + (f64::from(BLOCK) - 1.0) / 2.0;
        let mut residual = vec![f64::NAN; cells];
        for cy in 0..rows {
            for cx in 0..cols {
                let i = (cy * cols + cx) as usize;
                if count[i] > 0 {
                    residual[i] = sum[i] / f64::from(count[i]) - trend.at(centre(cx), centre(cy));
                }
            }
        }
        let radius = model.local_radius.div_ceil(BLOCK).max(1) as usize;
        let dilated = filter(
            &residual,
            cols as usize,
            rows as usize,
            radius,
            Extreme::Max,
        );
        let mut grid = filter(&dilated, cols as usize, rows as usize, radius, Extreme::Min);
        for cy in 0..rows {
            for cx in 0..cols {
                grid[(cy * cols + cx) as usize] += trend.at(centre(cx), centre(cy));
            }
        }
        Self { cols, rows, grid }
    }

    /// For each pixel column: the two block columns it lies between and the
    /// weight of the second.
    fn column_weights(&self, width: u32) -> Vec<(usize, usize, f32)> {
        (0..width)
            .map(|x| {
                let g = self.grid_coordinate(x, self.cols);
                let x0 = g.floor() as usize;
                (
                    x0,
                    (x0 + 1).min(self.cols as usize - 1),
                    (g - g.floor()) as f32,
                )
            })
            .collect()
    }

    /// The surface along pixel row `y` at each block column, interpolated
    /// between block rows.
    fn row_line(&self, y: u32, line: &mut [f32]) {
        let g = self.grid_coordinate(y, self.rows);
        let y0 = g.floor() as u32;
        let y1 = (y0 + 1).min(self.rows - 1);
        let f = g - g.floor();
        let (r0, r1) = ((y0 * self.cols) as usize, (y1 * self.cols) as usize);
        for (c, out) in line.iter_mut().enumerate() {
            *out = (self.grid[r0 + c] * (1.0 - f) + self.grid[r1 + c] * f) as f32;
        }
    }

    /// A pixel coordinate in block-centre units, clamped to the grid.
    fn grid_coordinate(&self, p: u32, cells: u32) -> f64 {
        let half = (f64::from(BLOCK) - 1.0) / 2.0;
        ((f64::from(p) - half) / f64::from(BLOCK)).clamp(0.0, f64::from(cells - 1))
    }
}

/// Which extreme a [`filter`] keeps.
#[derive(Clone, Copy)]
enum Extreme {
    Max,
    Min,
}

/// A separable max or min filter over a square of half-side `radius`
/// cells; NaN cells are ignored (a cell whose window is all NaN stays NaN).
/// Each 1-D pass is van Herk / Gil–Werman: prefix and suffix extremes
/// within blocks of the window's length, three comparisons per cell
/// whatever the radius.
fn filter(grid: &[f64], cols: usize, rows: usize, radius: usize, extreme: Extreme) -> Vec<f64> {
    match extreme {
        Extreme::Max => filter_with(grid, cols, rows, radius, f64::NEG_INFINITY, |a, b| {
            if b > a { b } else { a }
        }),
        Extreme::Min => filter_with(grid, cols, rows, radius, f64::INFINITY, |a, b| {
            if b < a { b } else { a }
        }),
    }
}

/// [`filter`] for one extreme, `pick` inlined.
fn filter_with(
    grid: &[f64],
    cols: usize,
    rows: usize,
    radius: usize,
    identity: f64,
    pick: impl Fn(f64, f64) -> f64 + Copy,
) -> Vec<f64> {
    // NaN becomes the identity of the extreme, so it never wins.
    let clean: Vec<f64> = grid
        .iter()
        .map(|&v| if v.is_nan() { identity } else { v })
        .collect();
    let mut across = vec![identity; clean.len()];
    let mut line = Vec::new();
    let mut out_line = Vec::new();
    for r in 0..rows {
        line.clear();
        line.extend_from_slice(&clean[r * cols..(r + 1) * cols]);
        van_herk(&line, radius, identity, pick, &mut out_line);
        across[r * cols..(r + 1) * cols].copy_from_slice(&out_line);
    }
    let mut out = vec![identity; clean.len()];
    for c in 0..cols {
        line.clear();
        line.extend((0..rows).map(|r| across[r * cols + c]));
        van_herk(&line, radius, identity, pick, &mut out_line);
        for (r, &v) in out_line.iter().enumerate() {
            out[r * cols + c] = v;
        }
    }
    for v in &mut out {
        if v.is_infinite() {
            *v = f64::NAN;
        }
    }
    out
}

/// `out[i]` = the extreme of `values[i − radius ..= i + radius]` (clipped).
fn van_herk(
    values: &[f64],
    radius: usize,
    identity: f64,
    pick: impl Fn(f64, f64) -> f64,
    out: &mut Vec<f64>,
) {
    let n = values.len();
    let length = 2 * radius + 1;
    // Pad `radius` identities on each side, then up to a whole number of blocks.
    let padded_len = (n + 2 * radius).div_ceil(length) * length;
    let mut padded = vec![identity; padded_len];
    padded[radius..radius + n].copy_from_slice(values);
    let mut prefix = padded.clone();
    let mut suffix = padded.clone();
    for block in (0..padded_len).step_by(length) {
        for i in block + 1..block + length {
            prefix[i] = pick(prefix[i - 1], padded[i]);
        }
        for i in (block..block + length - 1).rev() {
            suffix[i] = pick(suffix[i + 1], padded[i]);
        }
    }
    out.clear();
    // The window of output i is padded[i ..= i + length − 1]: the suffix of
    // its first block and the prefix of its last.
    out.extend((0..n).map(|i| pick(suffix[i], prefix[i + length - 1])));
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

    /// Least squares over about 1 500 sampled pixels, then `rounds` times
    /// again over those nearer than 2.5 median absolute residuals (parts and
    /// steps drop out). A level plane at the median depth when the fit is
    /// singular.
    fn fit(depth: &DepthImage, rounds: u32) -> Quadratic {
        let (w, h) = depth.dimensions();
        let step = ((f64::from(w) * f64::from(h) / 1500.0).sqrt().floor() as usize).max(1);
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
