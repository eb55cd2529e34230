//! Quadtree expansion of the part (§5.3): the root window, the windows kept at
//! each level, and the midline samples each window gives.
//!
//! Root: the bounding box of the boundary pixels (the part's bounding box: a
//! part's outermost pixels are boundary). Rooting the tree at the part rather
//! than at the whole frame makes a level mean the same sampling density
//! relative to the part whatever its size or position, so level 1's sixteen
//! windows all fall on the part (a 100-px part in a 640×480 frame would
//! otherwise sit inside one or two level-1 windows and waste three levels).
//! Growing the box by the finger depth would only move the midlines off the
//! part: collisions are checked on the full image, not on windows.
//!
//! Level `L` splits the root into a `2^(L+1)`-a-side grid (level 1: 16
//! windows; level 5: 4096), and each kept window gives at most two samples (its
//! x-midline and y-midline crossing), so a level samples at most 32, 128, 512,
//! 2048, 8192 points at levels 1..5: the "Number of Points" of Table 6.
//! Window edges are `left + floor(k·W/n)`, so every window at level `L+1` lies
//! inside exactly one window at level `L` and the tree is a true quadtree.

use crate::raster::{AxialSum, OrientationTable, Raster, is_boundary_level};

/// One boundary pixel: position and gray level (its coded normal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct BoundaryPixel {
    pub x: i32,
    pub y: i32,
    pub level: u8,
}

/// Every boundary pixel of the image, row-major, and their bounding box.
pub(crate) struct BoundarySet {
    pub pixels: Vec<BoundaryPixel>,
    /// Bounding box, half-open: `[left, right) × [top, bottom)`.
    pub left: i32,
    pub top: i32,
    pub right: i32,
    pub bottom: i32,
}

impl BoundarySet {
    /// One pass over the image, 32 bytes at a time: a block that is all
    /// background or all interior (most of the frame) is skipped with two
    /// word compares, and only the rest is looked at byte by byte.
    pub fn collect(raster: &Raster<'_>) -> Option<Self> {
        let mut pixels = Vec::new();
        let (mut left, mut top, mut right, mut bottom) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
        let mut visit = |x: i32, y: i32, g: u8| {
            if is_boundary_level(g) {
                left = left.min(x);
                right = right.max(x + 1);
                top = top.min(y);
                bottom = bottom.max(y + 1);
                pixels.push(BoundaryPixel { x, y, level: g });
            }
        };
        for y in 0..raster.height {
            let row = raster.row(y);
            let blocks = row.chunks_exact(32);
            let tail_start = row.len() - blocks.remainder().len();
            for (c, block) in blocks.enumerate() {
                let word = |i: usize| {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(&block[8 * i..8 * i + 8]);
                    u64::from_le_bytes(b)
                };
                let (w0, w1, w2, w3) = (word(0), word(1), word(2), word(3));
                if (w0 | w1 | w2 | w3) == 0 || (w0 & w1 & w2 & w3) == u64::MAX {
                    continue;
                }
                for (i, &g) in block.iter().enumerate() {
                    visit((c * 32 + i) as i32, y, g);
                }
            }
            for (i, &g) in row[tail_start..].iter().enumerate() {
                visit((tail_start + i) as i32, y, g);
            }
        }
        (!pixels.is_empty()).then_some(Self {
            pixels,
            left,
            top,
            right,
            bottom,
        })
    }

    /// Half the diagonal of the bounding box, px (at least 1): the centre
    /// distance scale of the cost.
    pub fn half_diagonal(&self) -> f64 {
        let w = f64::from(self.right - self.left);
        let h = f64::from(self.bottom - self.top);
        ((w * w + h * h).sqrt() / 2.0).max(1.0)
    }
}

/// A quadtree window, half-open `[x0, x1) × [y0, y1)`, with the axial
/// statistics of the boundary normals inside it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
    pub normals: AxialSum,
}

/// One level of the quadtree: an `n × n` grid over the root.
pub(crate) struct Level {
    pub n: u32,
    xs: Vec<i32>,
    ys: Vec<i32>,
    pub stats: Vec<AxialSum>,
    pub kept: Vec<bool>,
}

impl Level {
    /// Level `level` (1-based) of the tree over `set`'s bounding box. `parent`
    /// is the previous level (None at level 1, whose parent is the root, kept
    /// because it holds boundary). A window is kept when it holds at least
    /// `max(1, min_occupancy·area)` boundary pixels and its parent was kept.
    pub fn build(
        set: &BoundarySet,
        table: &OrientationTable,
        level: u8,
        min_occupancy: f64,
        parent: Option<&Level>,
    ) -> Self {
        let n = 1u32 << (u32::from(level) + 1);
        let edges = |lo: i32, hi: i32| -> Vec<i32> {
            let span = i64::from(hi - lo);
            (0..=i64::from(n))
                .map(|k| lo + (k * span / i64::from(n)) as i32)
                .collect()
        };
        let xs = edges(set.left, set.right);
        let ys = edges(set.top, set.bottom);
        let mut stats = vec![AxialSum::default(); (n * n) as usize];
        // Column and row → cell lookups: two divisions per pixel otherwise.
        let lookup =
            |span: i32| -> Vec<u32> { (0..span).map(|d| cell_index(d, span, n)).collect() };
        let (col, row) = (lookup(set.right - set.left), lookup(set.bottom - set.top));
        for p in &set.pixels {
            let i = col[(p.x - set.left) as usize];
            let j = row[(p.y - set.top) as usize];
            stats[(j * n + i) as usize].add(table, p.level);
        }
        let mut kept = vec![false; (n * n) as usize];
        for j in 0..n {
            for i in 0..n {
                let idx = (j * n + i) as usize;
                let parent_kept = parent.is_none_or(|p| p.kept[((j / 2) * p.n + i / 2) as usize]);
                let area = f64::from(xs[i as usize + 1] - xs[i as usize])
                    * f64::from(ys[j as usize + 1] - ys[j as usize]);
                let needed = (min_occupancy * area).max(1.0);
                kept[idx] = parent_kept && f64::from(stats[idx].n) >= needed;
            }
        }
        Self {
            n,
            xs,
            ys,
            stats,
            kept,
        }
    }

    /// Windows examined at this level: the four children of every window kept
    /// at the previous level (16 at level 1).
    pub fn examined(&self, parent: Option<&Level>) -> usize {
        parent.map_or(16, |p| 4 * p.kept.iter().filter(|&&k| k).count())
    }

    /// The kept windows, row-major (deterministic order).
    pub fn windows(&self) -> impl Iterator<Item = Window> + '_ {
        (0..self.n).flat_map(move |j| {
            (0..self.n).filter_map(move |i| {
                let idx = (j * self.n + i) as usize;
                self.kept[idx].then(|| self.window(i, j))
            })
        })
    }

    /// The spread of each window's normals (0 for an empty window), row-major.
    pub fn spreads(&self) -> Vec<f64> {
        self.stats.iter().map(AxialSum::std_dev).collect()
    }

    /// The index into [`Level::spreads`] of the window holding pixel (x, y)
    /// of the root box.
    pub fn window_index(&self, set: &BoundarySet, x: i32, y: i32) -> usize {
        let i = cell_index(x - set.left, set.right - set.left, self.n);
        let j = cell_index(y - set.top, set.bottom - set.top, self.n);
        (j * self.n + i) as usize
    }

    fn window(&self, i: u32, j: u32) -> Window {
        Window {
            x0: self.xs[i as usize],
            y0: self.ys[j as usize],
            x1: self.xs[i as usize + 1],
            y1: self.ys[j as usize + 1],
            normals: self.stats[(j * self.n + i) as usize],
        }
    }
}

/// The grid cell holding offset `d` (0 <= d < span) when `[0, span)` is cut
/// at `floor(k·span/n)`: the largest k with `floor(k·span/n) <= d`, which is
/// `ceil((d+1)·n/span) − 1`.
#[inline]
fn cell_index(d: i32, span: i32, n: u32) -> u32 {
    let (d, span, n) = (i64::from(d), i64::from(span), i64::from(n));
    (((d + 1) * n + span - 1) / span - 1) as u32
}

/// The midline samples of a window (§5.3): the boundary pixel on the vertical
/// midline nearest the window centre, and the one on the horizontal midline;
/// one sample when both are the same pixel.
pub(crate) fn midline_samples(raster: &Raster<'_>, w: &Window) -> [Option<(i32, i32)>; 2] {
    let xm = w.x0 + (w.x1 - w.x0) / 2;
    let ym = w.y0 + (w.y1 - w.y0) / 2;
    let vertical = nearest_on_line(w.y0, w.y1, ym, |y| raster.is_boundary(xm, y)).map(|y| (xm, y));
    let horizontal =
        nearest_on_line(w.x0, w.x1, xm, |x| raster.is_boundary(x, ym)).map(|x| (x, ym));
    if vertical == horizontal {
        [vertical, None]
    } else {
        [vertical, horizontal]
    }
}

/// The position in `[lo, hi)` nearest `mid` where `hit` holds, searching
/// outward from `mid` (ties go to the lower side).
fn nearest_on_line(lo: i32, hi: i32, mid: i32, hit: impl Fn(i32) -> bool) -> Option<i32> {
    let reach = (mid - lo).max(hi - 1 - mid);
    for r in 0..=reach {
        if mid - r >= lo && hit(mid - r) {
            return Some(mid - r);
        }
        if r > 0 && mid + r < hi && hit(mid + r) {
            return Some(mid + r);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma};
    use vgr_vision::BoundaryImage;

    /// A ring-ish random blob: boundary pixels scattered with gaps.
    fn scattered(seed: u64) -> BoundaryImage {
        let mut img = GrayImage::new(97, 61);
        let mut s = seed;
        for y in 0..61 {
            for x in 0..97 {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = (s >> 33) % 100;
                let g = match r {
                    0..=4 => 1 + ((s >> 20) % 254) as u8,
                    5..=30 => 255,
                    _ => 0,
                };
                img.put_pixel(x, y, Luma([g]));
            }
        }
        BoundaryImage::from_encoded(img)
    }

    #[test]
    fn cell_index_matches_the_edges() {
        for span in 1..40 {
            for n in [4u32, 8, 16, 64] {
                let edges: Vec<i64> = (0..=i64::from(n))
                    .map(|k| k * i64::from(span) / i64::from(n))
                    .collect();
                for d in 0..span {
                    let i = cell_index(d, span, n) as usize;
                    assert!(edges[i] <= i64::from(d) && i64::from(d) < edges[i + 1]);
                }
            }
        }
    }

    #[test]
    fn no_boundary_pixel_is_lost_at_any_level_and_counts_match_table_6() {
        let table = OrientationTable::new();
        for seed in 0..4 {
            let img = scattered(seed);
            let raster = Raster::new(&img);
            let set = BoundarySet::collect(&raster).expect("has boundary");
            let mut parent: Option<Level> = None;
            for level in 1..=6u8 {
                let lv = Level::build(&set, &table, level, 0.0, parent.as_ref());
                let windows: Vec<Window> = lv.windows().collect();
                for p in &set.pixels {
                    let inside = windows
                        .iter()
                        .filter(|w| w.x0 <= p.x && p.x < w.x1 && w.y0 <= p.y && p.y < w.y1)
                        .count();
                    assert_eq!(inside, 1, "pixel {p:?} at level {level}");
                }
                let total: u32 = windows.iter().map(|w| w.normals.n).sum();
                assert_eq!(total as usize, set.pixels.len());
                let samples: usize = windows
                    .iter()
                    .map(|w| midline_samples(&raster, w).iter().flatten().count())
                    .sum();
                assert!(samples <= 2 * 4usize.pow(u32::from(level) + 1));
                assert!(windows.len() <= 4usize.pow(u32::from(level) + 1));
                parent = Some(lv);
            }
        }
    }

    #[test]
    fn occupancy_prunes_sparse_windows_and_children_follow_parents() {
        let table = OrientationTable::new();
        let img = scattered(7);
        let raster = Raster::new(&img);
        let set = BoundarySet::collect(&raster).expect("has boundary");
        let l1 = Level::build(&set, &table, 1, 0.5, None);
        // 5 % of pixels are boundary: nothing reaches 50 %.
        assert_eq!(l1.windows().count(), 0);
        let l2 = Level::build(&set, &table, 2, 0.0, Some(&l1));
        assert_eq!(l2.windows().count(), 0);
    }

    #[test]
    fn midline_sample_is_the_crossing_nearest_the_centre() {
        // Horizontal boundary rows at y = 2 and y = 7 in a 10×10 window.
        let mut img = GrayImage::new(10, 10);
        for x in 0..10 {
            img.put_pixel(x, 2, Luma([128]));
            img.put_pixel(x, 7, Luma([128]));
        }
        let b = BoundaryImage::from_encoded(img);
        let r = Raster::new(&b);
        let w = Window {
            x0: 0,
            y0: 0,
            x1: 10,
            y1: 10,
            normals: AxialSum::default(),
        };
        // Centre (5, 5): the vertical midline hits y = 7 (distance 2) before
        // y = 2 (distance 3); the horizontal midline y = 5 crosses nothing.
        assert_eq!(midline_samples(&r, &w), [Some((5, 7)), None]);
    }
}
