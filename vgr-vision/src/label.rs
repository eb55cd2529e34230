//! 8-connected brushfire labelling (§3.1) with features accumulated during
//! the fill.

use image::{GrayImage, ImageBuffer, Luma};

use crate::blob::{Accumulator, Blob};
use crate::bytes::first_byte_with;

/// Label image (0 background, `k` for `blobs[k − 1]`) and the blobs in the
/// raster order of their first pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Labelling {
    /// One label per pixel.
    pub labels: ImageBuffer<Luma<u32>, Vec<u32>>,
    /// The blobs; `blobs[k − 1].label == k`.
    pub blobs: Vec<Blob>,
}

impl Labelling {
    /// The blob with label `label`, if any.
    pub fn blob(&self, label: u32) -> Option<&Blob> {
        let index = usize::try_from(label).ok()?.checked_sub(1)?;
        self.blobs.get(index)
    }

    /// A mask (255 on the blob, 0 elsewhere) of the blob with label `label`;
    /// all zero if there is no such blob.
    pub fn mask(&self, label: u32) -> GrayImage {
        let (w, h) = self.labels.dimensions();
        let raw = self
            .labels
            .as_raw()
            .iter()
            .map(|&l| if l == label && l != 0 { 255 } else { 0 })
            .collect();
        GrayImage::from_raw(w, h, raw).unwrap_or_else(|| GrayImage::new(w, h))
    }
}

/// Labels the 8-connected regions of nonzero pixels (§3.1) and measures each
/// one while it burns.
///
/// The brushfire keeps its pending seeds on an explicit stack (no
/// recursion), so an all-white 4096×4096 image is one blob, not a stack
/// overflow. It burns a horizontal run of pixels at a time; area, boundary
/// count, moments and bounding box are accumulated run by run during the same
/// fill; the chain-code perimeter length comes from one trace of the outer
/// contour starting at the blob's seed. Labels are numbered in the raster
/// order of the blobs' first pixels, so the result is deterministic.
///
/// ```
/// use image::{GrayImage, Luma};
/// let mut img = GrayImage::new(20, 10);
/// for y in 2..6 { for x in 2..8 { img.put_pixel(x, y, Luma([255])); } }
/// img.put_pixel(15, 8, Luma([255]));
/// let labelling = vgr_vision::label_blobs(&img);
/// assert_eq!(labelling.blobs.len(), 2);
/// assert_eq!(labelling.blobs[0].area, 24);
/// assert_eq!(labelling.blobs[0].centroid, (4.5, 3.5));
/// assert_eq!(labelling.labels.get_pixel(15, 8)[0], 2);
/// ```
pub fn label_blobs(image: &GrayImage) -> Labelling {
    let (w, h) = image.dimensions();
    let mut state: Vec<u8> = image.as_raw().iter().map(|&p| u8::from(p != 0)).collect();
    let mut labels = vec![0u32; state.len()];
    let blobs = brushfire(&mut state, w, h, Some(&mut labels));
    let labels = ImageBuffer::from_raw(w, h, labels).unwrap_or_else(|| ImageBuffer::new(w, h));
    Labelling { labels, blobs }
}

/// Pixel states during the fire.
const BACKGROUND: u8 = 0;
const UNBURNT: u8 = 1;
const BURNT: u8 = 2;

/// The brushfire over a state buffer (0 background, 1 foreground) of a
/// `w × h` image; foreground ends up 2. Writes labels when given a buffer.
///
/// The fire spreads by runs: a popped seed burns the whole horizontal run of
/// unburnt pixels through it, the run's features are added in closed form,
/// and every unburnt stretch touching the run (diagonals included) in the rows
/// above and below pushes one new seed. Same regions and features as burning
/// pixel by pixel, several times faster.
pub(crate) fn brushfire(
    state: &mut [u8],
    w: u32,
    h: u32,
    mut labels: Option<&mut [u32]>,
) -> Vec<Blob> {
    let (wu, hu) = (w as usize, h as usize);
    let mut blobs = Vec::new();
    if wu == 0 || hu == 0 || state.len() != wu * hu {
        return blobs;
    }
    let mut stack: Vec<(usize, usize)> = Vec::new();
    let mut from = 0;
    while let Some(start) = next_unburnt(state, from) {
        from = start + 1;
        let label = blobs.len() as u32 + 1;
        let seed = (start % wu, start / wu);
        let mut acc = Accumulator::new((seed.0 as u32, seed.1 as u32));
        burn_runs(state, wu, hu, seed, true, &mut stack, |state, y, xl, xr| {
            if let Some(labels) = labels.as_deref_mut() {
                labels[y * wu + xl..=y * wu + xr].fill(label);
            }
            let boundary = run_boundary_count(state, wu, hu, y, xl, xr);
            let on_border = xl == 0 || xr + 1 == wu || y == 0 || y + 1 == hu;
            acc.add_run(y as u32, xl as u32, xr as u32, boundary, on_border);
        });
        let length = outer_contour_length(state, w, h, (seed.0 as u32, seed.1 as u32));
        blobs.push(acc.finish(label, length));
    }
    blobs
}

/// Burns the 8-connected (or, without `diagonal`, 4-connected) region of
/// unburnt (1) pixels containing `seed` run by run, calling
/// `on_run(state, y, xl, xr)` after each run `xl..=xr` of row `y` is burnt (2).
/// `stack` is scratch space (left empty).
pub(crate) fn burn_runs(
    state: &mut [u8],
    w: usize,
    h: usize,
    seed: (usize, usize),
    diagonal: bool,
    stack: &mut Vec<(usize, usize)>,
    mut on_run: impl FnMut(&[u8], usize, usize, usize),
) {
    stack.clear();
    stack.push(seed);
    while let Some((x, y)) = stack.pop() {
        let row = y * w;
        if state[row + x] != UNBURNT {
            continue;
        }
        let (mut xl, mut xr) = (x, x);
        while xl > 0 && state[row + xl - 1] == UNBURNT {
            xl -= 1;
        }
        while xr + 1 < w && state[row + xr + 1] == UNBURNT {
            xr += 1;
        }
        state[row + xl..=row + xr].fill(BURNT);
        on_run(state, y, xl, xr);
        // Seeds in the neighbouring rows, one per unburnt stretch within
        // [xl − 1, xr + 1] (8-connectivity) or [xl, xr] (4-connectivity).
        let (lo, hi) = if diagonal {
            (xl.saturating_sub(1), (xr + 1).min(w - 1))
        } else {
            (xl, xr)
        };
        for ny in [y.wrapping_sub(1), y + 1] {
            if ny >= h {
                continue;
            }
            let nrow = ny * w;
            let mut nx = lo;
            while nx <= hi {
                if state[nrow + nx] == UNBURNT {
                    stack.push((nx, ny));
                    while nx <= hi && state[nrow + nx] == UNBURNT {
                        nx += 1;
                    }
                } else {
                    nx += 1;
                }
            }
        }
    }
}

/// Boundary pixels (a 4-neighbour in the background or off the image) in the
/// burnt run `[xl, xr]` of row `y`. States only go 1 → 2, so "background" is
/// simply state 0 at any time during the fire.
fn run_boundary_count(state: &[u8], w: usize, h: usize, y: usize, xl: usize, xr: usize) -> u64 {
    let row = y * w;
    let edge_row = y == 0 || y + 1 == h;
    let left_open = xl == 0 || state[row + xl - 1] == BACKGROUND;
    let right_open = xr + 1 == w || state[row + xr + 1] == BACKGROUND;
    let vertical_open =
        |x: usize| edge_row || state[row - w + x] == BACKGROUND || state[row + w + x] == BACKGROUND;
    let mut count = if edge_row {
        (xr - xl + 1) as u64
    } else {
        let above = &state[row - w + xl..=row - w + xr];
        let below = &state[row + w + xl..=row + w + xr];
        above
            .iter()
            .zip(below)
            .filter(|&(&a, &b)| a == BACKGROUND || b == BACKGROUND)
            .count() as u64
    };
    // The run's ends may be boundary through their horizontal neighbours.
    let end_open = |x: usize| (x == xl && left_open) || (x == xr && right_open);
    if end_open(xl) && !vertical_open(xl) {
        count += 1;
    }
    if xr != xl && end_open(xr) && !vertical_open(xr) {
        count += 1;
    }
    count
}

/// Index of the first unburnt pixel at or after `from`. Scans 16 bytes at a
/// time: states are 0, 1 or 2, so a byte is unburnt exactly when its lowest
/// bit is set. (A byte-wise scan was half of `find_target`'s time.)
fn next_unburnt(state: &[u8], from: usize) -> Option<usize> {
    const _: () = assert!(UNBURNT == 1 && BURNT & 1 == 0 && BACKGROUND & 1 == 0);
    first_byte_with(state.get(from..)?, UNBURNT).map(|i| from + i)
}

/// Moore-neighbour directions, clockwise on screen (y down), starting West.
const DIRS: [(i64, i64); 8] = [
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
];

/// Vossepoel & Smeulders' (1982) corrected chain-code weights: axis steps,
/// diagonal steps and corners (direction changes). Unlike a single factor on
/// `n_e + √2·n_o` (Kulpa's 0.948, ±5 % with orientation) they keep straight
/// edges at every angle within about 1 %.
const VS_AXIS: f64 = 0.980;
const VS_DIAGONAL: f64 = 1.406;
const VS_CORNER: f64 = 0.091;

/// Corrected chain-code length of the outer contour of the blob whose first
/// raster pixel is `seed` (see [`Blob::perimeter_length`]). Any nonzero pixel
/// 8-adjacent to the blob belongs to it, so "nonzero" is the membership test.
fn outer_contour_length(state: &[u8], w: u32, h: u32, seed: (u32, u32)) -> f64 {
    let fg = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(w)
            && y < i64::from(h)
            && state[y as usize * w as usize + x as usize] != BACKGROUND
    };
    let start = (i64::from(seed.0), i64::from(seed.1));
    // Moore tracing: sweep clockwise around the current pixel from the
    // backtrack direction (a background neighbour) to the next contour pixel.
    // The seed's West neighbour is background (nothing precedes it in raster
    // order), so the first sweep starts there.
    let next = |c: (i64, i64), back: usize| -> Option<(usize, usize)> {
        (1..=8).map(|i| (back + i) % 8).find_map(|k| {
            let (dx, dy) = DIRS[k];
            fg(c.0 + dx, c.1 + dy).then(|| {
                // The new backtrack is the swept pixel before the hit, seen
                // from the new pixel.
                let (bx, by) = DIRS[(k + 7) % 8];
                let rel = (c.0 + bx - (c.0 + dx), c.1 + by - (c.1 + dy));
                let back = DIRS.iter().position(|&d| d == rel).unwrap_or(0);
                (k, back)
            })
        })
    };
    let Some((first_k, first_back)) = next(start, 0) else {
        // A lone pixel: no steps, only the half-pixel offset.
        return std::f64::consts::PI;
    };
    let (mut axis, mut diagonal, mut corners) = (0u64, 0u64, 0u64);
    let (mut c, mut k, mut back) = (start, first_k, first_back);
    // Jacob's stopping criterion: stop on leaving the seed the way we first
    // left it. Each pixel is left in at most 8 directions, which bounds the
    // loop even for malformed input.
    let limit = 8 * (u64::from(w) * u64::from(h)) + 8;
    loop {
        if k % 2 == 0 {
            axis += 1
        } else {
            diagonal += 1
        }
        c = (c.0 + DIRS[k].0, c.1 + DIRS[k].1);
        let Some((nk, nb)) = next(c, back) else { break };
        corners += u64::from(nk != k);
        if (c == start && nk == first_k) || axis + diagonal >= limit {
            break;
        }
        (k, back) = (nk, nb);
    }
    VS_AXIS * axis as f64 + VS_DIAGONAL * diagonal as f64 - VS_CORNER * corners as f64
        + std::f64::consts::PI
}

/// Burns only the blob containing `seed` in a 0/1 state buffer and returns
/// its mask (255 on the blob, 0 elsewhere) as raw `w × h` bytes.
pub(crate) fn burn_one(state: &mut [u8], w: u32, h: u32, seed: (u32, u32)) -> Vec<u8> {
    let (wu, hu) = (w as usize, h as usize);
    let mut mask = vec![0u8; state.len()];
    if seed.0 >= w || seed.1 >= h || state.len() != wu * hu {
        return mask;
    }
    let mut stack = Vec::new();
    let seed = (seed.0 as usize, seed.1 as usize);
    burn_runs(state, wu, hu, seed, true, &mut stack, |_, y, xl, xr| {
        mask[y * wu + xl..=y * wu + xr].fill(255);
    });
    mask
}
