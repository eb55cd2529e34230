//! Several parts in view (a tray): every candidate part of a frame, with
//! touching parts separated where the image allows ([`find_parts`]).

use image::{GrayImage, Luma};

use crate::blob::Blob;
use crate::error::VisionError;
use crate::label::{brushfire, label_blobs};
use crate::target::{BlobFilter, ThresholdLevel, part_states};
use crate::threshold::Polarity;

/// Everything [`find_parts`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct PartsConfig {
    /// Bright parts on a dark table, or dark on bright.
    pub polarity: Polarity,
    /// Fixed or automatic threshold level.
    pub level: ThresholdLevel,
    /// Size, shape and position filters, applied to the blobs before they
    /// are split and to the pieces after.
    pub filter: BlobFilter,
    /// Split touching parts (default true).
    pub separate: bool,
    /// Cores are where the distance to the background is at least this
    /// fraction of the blob's largest (default 0.5, in `(0, 1)`).
    pub core_fraction: f64,
    /// Smallest core that counts as a part's, px (default 20).
    pub min_core_area: u64,
    /// A peak of the distance below the cores' level is a part of its own
    /// when the saddle that joins it to the rest is below this fraction of
    /// the lower peak (default 0.7, in `(0, 1)`; see [`find_parts`]'
    /// method).
    pub neck_fraction: f64,
    /// Smallest region above such a saddle that counts as a part's, px
    /// (default 100, the size filter's default least area).
    pub min_piece_area: u64,
    /// A blob that stays whole is marked merged when its area over its
    /// convex hull's is below this (default 0.8, in `[0, 1]`; 0 never
    /// marks it). Two equal discs touching at a point have 0.88 and are
    /// split by their cores; the default marks only blobs much less convex
    /// than that.
    pub min_solidity: f64,
}

impl Default for PartsConfig {
    fn default() -> Self {
        Self {
            polarity: Polarity::default(),
            level: ThresholdLevel::default(),
            filter: BlobFilter::default(),
            separate: true,
            core_fraction: 0.5,
            min_core_area: 20,
            neck_fraction: 0.7,
            min_piece_area: 100,
            min_solidity: 0.8,
        }
    }
}

impl PartsConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), VisionError> {
        self.filter.validate()?;
        if !(self.core_fraction > 0.0 && self.core_fraction < 1.0) {
            return Err(VisionError::InvalidParameter {
                name: "core_fraction",
                reason: format!("must be in (0, 1), got {}", self.core_fraction),
            });
        }
        if !(self.neck_fraction > 0.0 && self.neck_fraction < 1.0) {
            return Err(VisionError::InvalidParameter {
                name: "neck_fraction",
                reason: format!("must be in (0, 1), got {}", self.neck_fraction),
            });
        }
        if !(0.0..=1.0).contains(&self.min_solidity) {
            return Err(VisionError::InvalidParameter {
                name: "min_solidity",
                reason: format!("must be in [0, 1], got {}", self.min_solidity),
            });
        }
        Ok(())
    }
}

/// One candidate part.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundPart {
    /// Its blob features (of the piece, when it was split off a blob).
    pub blob: Blob,
    /// Its own mask in the frame: 255 on its pixels, 0 elsewhere.
    pub mask: GrayImage,
    /// It was split off a blob of several touching parts; the value is how
    /// many parts that blob held.
    pub split_from: Option<usize>,
    /// It is probably several touching parts that could not be separated
    /// (see [`find_parts`]' limits): do not grasp it as one.
    pub merged: bool,
}

/// Every candidate part of `image`, largest first (ties: raster order of
/// their first pixel), with touching parts separated where the image
/// allows.
///
/// # Method
///
/// Threshold and label as [`find_target`](crate::find_target) does, then
/// look at each blob that passes the filter. Parts that touch make one
/// blob whose silhouette is pinched where they meet. Inside the blob, the
/// distance to the background (a 3-4 chamfer distance) has a peak in each
/// part and falls to a saddle at the pinch. The distance is flooded from
/// the top down (a watershed): each pixel joins the region of its
/// neighbours, and where two regions meet, at a saddle of distance `s`,
/// they stay apart in two cases.
///
/// - **Both are cores**: each holds `min_core_area` pixels at least
///   `core_fraction` of the blob's largest distance, and `s` is below that
///   level. The cores of two parts of similar size fall apart there.
/// - **One is not a core, the neck is narrow for both, and both are big**:
///   `s < neck_fraction × min(peak₁, peak₂)`, and each region already holds
///   `min_piece_area` pixels. This finds a small part touching a large one,
///   which never reaches the large one's core level (a plug against a
///   cup); the lobes of a crumpled part join their own part at a wide
///   neck, so they stay with it.
///
/// Otherwise the two regions are one. The regions that stay apart are the
/// pieces; every pixel belongs to the region it was flooded from, so a
/// split runs along the pinch.
///
/// # Limits
///
/// - **Two parts touching along a wide contact** (two boxes side by side,
///   or tall parts whose sides, seen in perspective, bridge the gap) have
///   no pinch. Their blob keeps one core and comes back whole. If its
///   convexity (area over convex-hull area) is below `min_solidity`, or its
///   area above the filter's largest, it is marked [`FoundPart::merged`]
///   rather than taken for one part.
/// - **One part with a waist** (a dumbbell, an elbow) can split like two
///   touching parts. `core_fraction` sets how deep a waist must be: at the
///   default 0.5, a waist narrower than half the part's widest inscribed
///   circle splits it. For peaks below the cores' level, `neck_fraction`
///   does: on the simulator's library, every part alone, at 24 headings
///   and two heights, keeps a ratio of saddle to lower peak of at least
///   0.75 (the sleeve's ring; the cups 0.89 and up), so none splits at the
///   default 0.7.
/// - **Pieces that fail the filter** are not returned as parts. When
///   splitting would leave a piece below the smallest accepted area, the
///   blob stays whole and is marked merged.
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::InvalidParameter`] (bad
/// config). No part in view is an empty list, not an error.
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_vision::{PartsConfig, find_parts};
/// // Two discs of radius 30 that touch, and a third apart.
/// let frame = GrayImage::from_fn(400, 200, |x, y| {
///     let inside = |cx: f64, cy: f64| (x as f64 - cx).hypot(y as f64 - cy) <= 30.0;
///     Luma([if inside(80.0, 100.0) || inside(140.5, 100.0) || inside(300.0, 100.0) { 220 } else { 30 }])
/// });
/// let parts = find_parts(&frame, &PartsConfig::default())?;
/// assert_eq!(parts.len(), 3);
/// assert_eq!(parts.iter().filter(|p| p.split_from == Some(2)).count(), 2);
/// assert!(parts.iter().all(|p| !p.merged));
/// # Ok::<(), vgr_vision::VisionError>(())
/// ```
pub fn find_parts(image: &GrayImage, config: &PartsConfig) -> Result<Vec<FoundPart>, VisionError> {
    config.validate()?;
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    let states = part_states(image, config.polarity, config.level.level_for(image));
    let mut burnt = states.clone();
    let mut labels = vec![0u32; states.len()];
    let blobs = brushfire(&mut burnt, w, h, Some(&mut labels));
    let mut parts = Vec::new();
    for blob in &blobs {
        if !config.filter.accepts(blob) && blob.area <= config.filter.max_area {
            continue;
        }
        let mask = blob_mask(&labels, blob.label, w, h);
        let pieces = if config.separate {
            split(&mask, blob, config)
        } else {
            Vec::new()
        };
        let kept: Vec<FoundPart> = pieces
            .iter()
            .filter_map(|piece| {
                let labelling = label_blobs(piece);
                let b = labelling.blobs.into_iter().max_by_key(|b| b.area)?;
                Some(FoundPart {
                    blob: b,
                    mask: piece.clone(),
                    split_from: Some(pieces.len()),
                    merged: false,
                })
            })
            .collect();
        if pieces.len() >= 2 && kept.iter().all(|p| config.filter.accepts(&p.blob)) {
            parts.extend(kept);
            continue;
        }
        if !config.filter.accepts(blob) && blob.area > config.filter.max_area {
            // Too large for one part and not separable: report it merged.
            parts.push(FoundPart {
                blob: blob.clone(),
                mask,
                split_from: None,
                merged: true,
            });
            continue;
        }
        let merged = pieces.len() >= 2 || solidity(blob, &labels, w) < config.min_solidity;
        parts.push(FoundPart {
            blob: blob.clone(),
            mask,
            split_from: None,
            merged,
        });
    }
    parts.sort_by_key(|p| std::cmp::Reverse(p.blob.area));
    Ok(parts)
}

/// The mask of label `label`.
fn blob_mask(labels: &[u32], label: u32, w: u32, h: u32) -> GrayImage {
    let raw = labels
        .iter()
        .map(|&l| if l == label { 255 } else { 0 })
        .collect();
    GrayImage::from_raw(w, h, raw).unwrap_or_else(|| GrayImage::new(w, h))
}

/// The pieces of a blob with two or more parts joined at a neck, or
/// nothing.
fn split(mask: &GrayImage, blob: &Blob, config: &PartsConfig) -> Vec<GrayImage> {
    let (w, h) = mask.dimensions();
    let bb = blob.bbox;
    // Work in the blob's box with a one-pixel background margin all round
    // (beyond the image where the blob touches its edge): every inside
    // pixel then has its eight neighbours in the box.
    let (x0, y0) = (i64::from(bb.left) - 1, i64::from(bb.top) - 1);
    let (bw, bh) = (
        (bb.right - bb.left + 3) as usize,
        (bb.bottom - bb.top + 3) as usize,
    );
    let inside: Vec<bool> = (0..bh)
        .flat_map(|j| (0..bw).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (x, y) = (x0 + i as i64, y0 + j as i64);
            x >= 0
                && y >= 0
                && mask
                    .get_pixel_checked(x as u32, y as u32)
                    .is_some_and(|p| p[0] != 0)
        })
        .collect();
    let distance = chamfer(&inside, bw, bh);
    let region = flood(&inside, &distance, bw, config);
    let mut roots: Vec<usize> = region.iter().flatten().copied().collect();
    roots.sort_unstable();
    roots.dedup();
    if roots.len() < 2 {
        return Vec::new();
    }
    roots
        .iter()
        .map(|&root| {
            let mut piece = GrayImage::new(w, h);
            for j in 0..bh {
                for i in 0..bw {
                    if region[j * bw + i] == Some(root) {
                        // Inside pixels lie in the image (the margin never is).
                        let (x, y) = ((x0 + i as i64) as u32, (y0 + j as i64) as u32);
                        piece.put_pixel(x, y, Luma([255]));
                    }
                }
            }
            piece
        })
        .collect()
}

/// The watershed of `distance` over `inside`, with regions kept apart
/// only between cores or at narrow necks (see [`find_parts`]' method):
/// each inside pixel's region, named by its root pixel.
fn flood(inside: &[bool], distance: &[u32], w: usize, config: &PartsConfig) -> Vec<Option<usize>> {
    // The inside pixels by falling distance, raster order within a level
    // (a counting sort: distances are small integers).
    let top = distance.iter().copied().max().unwrap_or(0) as usize;
    let mut starts = vec![0usize; top + 2];
    for (k, &d) in distance.iter().enumerate() {
        if inside[k] {
            starts[top - d as usize + 1] += 1;
        }
    }
    for i in 1..starts.len() {
        starts[i] += starts[i - 1];
    }
    let mut order = vec![0usize; starts[top + 1]];
    for (k, &d) in distance.iter().enumerate() {
        if inside[k] {
            let slot = &mut starts[top - d as usize];
            order[*slot] = k;
            *slot += 1;
        }
    }
    let largest = order.first().map_or(0, |&k| distance[k]);
    let mut flood = Flood {
        w,
        distance,
        config,
        core_level: ((config.core_fraction * f64::from(largest)).ceil() as u32).max(1),
        parent: (0..inside.len()).collect(),
        peak: vec![0; inside.len()],
        area: vec![0; inside.len()],
        core_area: vec![0; inside.len()],
        owner: vec![None; inside.len()],
    };
    // Level by level, from the top: within a level, breadth first from the
    // pixels that touch a region already, so that regions spread along a
    // level evenly; then the level's new peaks, each with its plateau.
    let mut queue = std::collections::VecDeque::new();
    let mut start = 0;
    while start < order.len() {
        let level = distance[order[start]];
        let end = order[start..]
            .iter()
            .position(|&k| distance[k] != level)
            .map_or(order.len(), |n| start + n);
        queue.extend(order[start..end].iter().copied().filter(|&k| {
            flood
                .neighbours(k)
                .iter()
                .any(|&n| flood.owner[n].is_some())
        }));
        for seed in std::iter::once(None).chain(order[start..end].iter().map(Some)) {
            if let Some(&k) = seed
                && flood.owner[k].is_none()
            {
                queue.push_back(k);
            }
            while let Some(k) = queue.pop_front() {
                if flood.owner[k].is_some() {
                    continue;
                }
                flood.take(k);
                for n in flood.neighbours(k) {
                    if flood.owner[n].is_none() && inside[n] && distance[n] == level {
                        queue.push_back(n);
                    }
                }
            }
        }
        start = end;
    }
    let Flood {
        mut parent, owner, ..
    } = flood;
    owner
        .into_iter()
        .map(|o| o.map(|o| root(&mut parent, o)))
        .collect()
}

/// The state of [`flood`]: a union-find over pixels whose roots carry
/// their region's peak, area, and area at or above the cores' level.
struct Flood<'a> {
    w: usize,
    distance: &'a [u32],
    config: &'a PartsConfig,
    core_level: u32,
    parent: Vec<usize>,
    peak: Vec<u32>,
    area: Vec<u64>,
    core_area: Vec<u64>,
    owner: Vec<Option<usize>>,
}

impl Flood<'_> {
    /// The eight neighbours of inside pixel `k` (all in the box: it has a
    /// background margin).
    fn neighbours(&self, k: usize) -> [usize; 8] {
        let w = self.w;
        [
            k - 1,
            k + 1,
            k - w,
            k + w,
            k - w - 1,
            k - w + 1,
            k + w - 1,
            k + w + 1,
        ]
    }

    /// Floods pixel `k`: it joins the region of its highest flooded
    /// neighbour (or starts one), and the other regions it touches merge
    /// into that one unless they stay apart here.
    fn take(&mut self, k: usize) {
        let level = self.distance[k];
        // The regions it touches, the one it comes down from (its highest
        // neighbour's) first: a pixel on a watershed line next to a region
        // that reached it along the line stays with its own slope.
        let mut touched = [(0u32, 0usize); 8];
        let mut count = 0;
        let mut one_region = true;
        for n in self.neighbours(k) {
            if let Some(o) = self.owner[n] {
                let r = root(&mut self.parent, o);
                one_region &= count == 0 || touched[0].1 == r;
                touched[count] = (self.distance[n], r);
                count += 1;
            }
        }
        if one_region && count > 0 {
            // The common case, inside one region: join it.
            let into = touched[0].1;
            self.area[into] += 1;
            if level >= self.core_level {
                self.core_area[into] += 1;
            }
            self.owner[k] = Some(into);
            return;
        }
        let touched = &mut touched[..count];
        touched.sort_unstable_by_key(|&(d, r)| (std::cmp::Reverse(d), r));
        let mut regions = [0usize; 8];
        let mut distinct = 0;
        for &(_, r) in touched.iter() {
            if !regions[..distinct].contains(&r) {
                regions[distinct] = r;
                distinct += 1;
            }
        }
        let met = &regions[..distinct];
        let into = match met.first() {
            None => {
                self.peak[k] = level;
                k
            }
            Some(&first) => {
                for &other in &met[1..] {
                    let (a, b) = (root(&mut self.parent, first), root(&mut self.parent, other));
                    if a != b && !self.apart(a, b, level) {
                        self.parent[b] = a;
                        self.peak[a] = self.peak[a].max(self.peak[b]);
                        self.area[a] += self.area[b];
                        self.core_area[a] += self.core_area[b];
                    }
                }
                root(&mut self.parent, first)
            }
        };
        self.area[into] += 1;
        if level >= self.core_level {
            self.core_area[into] += 1;
        }
        self.owner[k] = Some(into);
    }

    /// Regions `a` and `b`, meeting at a saddle of distance `level`, are
    /// two parts.
    fn apart(&self, a: usize, b: usize, level: u32) -> bool {
        let c = self.config;
        let is_core = |r: usize| self.core_area[r] >= c.min_core_area;
        if level >= self.core_level {
            false
        } else if is_core(a) && is_core(b) {
            true
        } else {
            let lower = f64::from(self.peak[a].min(self.peak[b]));
            f64::from(level) < c.neck_fraction * lower
                && self.area[a] >= c.min_piece_area
                && self.area[b] >= c.min_piece_area
        }
    }
}

/// The root of `k` in the union-find `parent`, halving the path.
fn root(parent: &mut [usize], mut k: usize) -> usize {
    while parent[k] != k {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    k
}

/// The 3-4 chamfer distance to the nearest background pixel (off the box
/// is background), in thirds of a pixel.
fn chamfer(inside: &[bool], w: usize, h: usize) -> Vec<u32> {
    const FAR: u32 = u32::MAX / 4;
    let mut d: Vec<u32> = inside.iter().map(|&i| if i { FAR } else { 0 }).collect();
    let at = |d: &[u32], i: isize, j: isize| -> u32 {
        if i < 0 || j < 0 || i >= w as isize || j >= h as isize {
            0
        } else {
            d[j as usize * w + i as usize]
        }
    };
    for j in 0..h as isize {
        for i in 0..w as isize {
            let k = j as usize * w + i as usize;
            if d[k] == 0 {
                continue;
            }
            let v = (at(&d, i - 1, j) + 3)
                .min(at(&d, i, j - 1) + 3)
                .min(at(&d, i - 1, j - 1) + 4)
                .min(at(&d, i + 1, j - 1) + 4);
            d[k] = d[k].min(v);
        }
    }
    for j in (0..h as isize).rev() {
        for i in (0..w as isize).rev() {
            let k = j as usize * w + i as usize;
            if d[k] == 0 {
                continue;
            }
            let v = (at(&d, i + 1, j) + 3)
                .min(at(&d, i, j + 1) + 3)
                .min(at(&d, i + 1, j + 1) + 4)
                .min(at(&d, i - 1, j + 1) + 4);
            d[k] = d[k].min(v);
        }
    }
    d
}

/// Area over convex-hull area, the hull taken over the pixels' corners.
fn solidity(blob: &Blob, labels: &[u32], w: u32) -> f64 {
    let bb = blob.bbox;
    let mut corners = Vec::new();
    for y in bb.top..=bb.bottom {
        let row = (y as usize) * (w as usize);
        let xs = (bb.left..=bb.right).filter(|&x| labels[row + x as usize] == blob.label);
        // Each row's extreme pixels carry the hull.
        let (first, last) = xs.fold((None, None), |(f, _), x| (f.or(Some(x)), Some(x)));
        if let (Some(a), Some(b)) = (first, last) {
            let (y0, y1) = (f64::from(y), f64::from(y) + 1.0);
            corners.extend([
                (f64::from(a), y0),
                (f64::from(a), y1),
                (f64::from(b) + 1.0, y0),
                (f64::from(b) + 1.0, y1),
            ]);
        }
    }
    let hull = convex_hull(corners);
    let area: f64 = hull
        .iter()
        .zip(hull.iter().cycle().skip(1))
        .map(|(p, q)| p.0 * q.1 - q.0 * p.1)
        .sum::<f64>()
        .abs()
        / 2.0;
    if area > 0.0 {
        (blob.area as f64 / area).min(1.0)
    } else {
        1.0
    }
}

/// Andrew's monotone chain.
fn convex_hull(mut points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(points.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}
