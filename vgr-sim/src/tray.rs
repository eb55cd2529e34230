//! Trays: several parts from the library on the table at once, some
//! touching, with the ground truth a tray test needs (issue 15's scenes).
//!
//! [`lay_out_tray`] places the parts one by one at seeded random poses.
//! Each new part is either set against one already placed (so that the two
//! outlines touch: a gap under [`TOUCH_GAP_MM`]) or kept at least `min_gap_mm`
//! away from every other. Parts never overlap, and every pair's true gap is
//! in the returned [`Tray`].

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cell::SimCell;
use crate::error::SimError;
use crate::geometry::{P2, Rigid2};
use crate::parts::LibraryPart;
use crate::state::{PartId, PartPose};

/// Largest gap between two outlines that counts as touching, mm (a fraction
/// of a pixel at the cell's scales, so the camera sees one blob).
pub const TOUCH_GAP_MM: f64 = 0.5;

/// Most parts a tray may hold.
pub const MAX_TRAY_PARTS: usize = 32;

/// How a tray is laid out.
#[derive(Debug, Clone, PartialEq)]
pub struct TrayConfig {
    /// How many parts, `1..=`[`MAX_TRAY_PARTS`]. Default 8.
    pub parts: usize,
    /// The chance that a part is set touching one already placed, `[0, 1]`.
    /// Default 0.25.
    pub touching: f64,
    /// The table area the parts' centres lie in, mm: `[x_min, x_max,
    /// y_min, y_max]`. Default `[-110, 190, -100, 100]`, around the arm's
    /// home and clear of the bins at y = ±170.
    pub area: [f64; 4],
    /// The gap kept between parts that are not set touching, mm. Default 10.
    pub min_gap_mm: f64,
    /// The parts drawn from, uniformly. Default [`LibraryPart::SORTING`]:
    /// the cups in every condition and the plug.
    pub library: Vec<LibraryPart>,
}

impl Default for TrayConfig {
    fn default() -> Self {
        Self {
            parts: 8,
            touching: 0.25,
            area: [-110.0, 190.0, -100.0, 100.0],
            min_gap_mm: 10.0,
            library: LibraryPart::SORTING.to_vec(),
        }
    }
}

impl TrayConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad =
            |name: &'static str, reason: String| Err(SimError::InvalidConfig { name, reason });
        if !(1..=MAX_TRAY_PARTS).contains(&self.parts) {
            return bad(
                "tray.parts",
                format!("must be in 1..={MAX_TRAY_PARTS}, got {}", self.parts),
            );
        }
        if !(0.0..=1.0).contains(&self.touching) {
            return bad(
                "tray.touching",
                format!("must be in [0, 1], got {}", self.touching),
            );
        }
        let [x0, x1, y0, y1] = self.area;
        if !(self.area.iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1) {
            return bad(
                "tray.area",
                format!("must be finite with min < max, got {:?}", self.area),
            );
        }
        if !(self.min_gap_mm.is_finite() && self.min_gap_mm >= TOUCH_GAP_MM) {
            return bad(
                "tray.min_gap_mm",
                format!(
                    "must be finite and at least {TOUCH_GAP_MM}, got {}",
                    self.min_gap_mm
                ),
            );
        }
        if self.library.is_empty() {
            return bad("tray.library", "must name at least one part".into());
        }
        Ok(())
    }
}

/// One part of a tray.
#[derive(Debug, Clone, PartialEq)]
pub struct TrayPart {
    /// Its id in the simulator.
    pub id: PartId,
    /// Which library part.
    pub part: LibraryPart,
    /// Where it lies.
    pub pose: PartPose,
}

/// A laid-out tray and its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Tray {
    /// The parts, in the order they were placed.
    pub parts: Vec<TrayPart>,
    /// The gap between every pair of outlines, mm: `gaps[i][j]` for parts
    /// `i` and `j` (0 on the diagonal).
    pub gaps: Vec<Vec<f64>>,
}

impl Tray {
    /// The pairs `(i, j)`, `i < j`, whose outlines touch.
    pub fn touching_pairs(&self) -> Vec<(usize, usize)> {
        let n = self.parts.len();
        (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| self.gaps[i][j] <= TOUCH_GAP_MM)
            .collect()
    }
}

/// Clears the table and lays out a tray on it, from `seed` (the same seed
/// gives the same tray).
///
/// Errors: an invalid config; [`SimError::InvalidConfig`] when the parts do
/// not fit the area (no layout in 20 attempts of 300 poses per part).
pub fn lay_out_tray(sim: &SimCell, config: &TrayConfig, seed: u64) -> Result<Tray, SimError> {
    config.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7A_u64.rotate_left(56));
    // Sequential placement can paint itself into a corner: start over (with
    // the generator's next draws) a few times before giving up.
    let mut last = None;
    for _ in 0..RESTARTS {
        match try_lay_out(sim, config, &mut rng) {
            Ok(tray) => return Ok(tray),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(SimError::InvalidConfig {
        name: "tray",
        reason: "no layout".into(),
    }))
}

/// Layouts tried before [`lay_out_tray`] gives up.
const RESTARTS: usize = 20;
/// Poses tried per part within one layout.
const TRIES: usize = 300;

fn try_lay_out(sim: &SimCell, config: &TrayConfig, rng: &mut ChaCha8Rng) -> Result<Tray, SimError> {
    sim.clear_parts();
    let [x0, x1, y0, y1] = config.area;
    let mut placed: Vec<(TrayPart, Vec<P2>)> = Vec::new();
    for _ in 0..config.parts {
        let kind = config.library[rng.random_range(0..config.library.len())];
        let part = kind.part();
        let ring = part.outline().outer().to_vec();
        let radius = part.outline().radius();
        let mut found = None;
        for _ in 0..TRIES {
            let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let against = (!placed.is_empty() && rng.random_range(0.0..1.0) < config.touching)
                .then(|| rng.random_range(0..placed.len()));
            let (x, y) = match against {
                Some(k) => {
                    // Slide in from far along a random direction until the
                    // outlines meet: the largest clear distance, by bisection.
                    let (other, other_ring) = &placed[k];
                    let dir = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                    let (c, s) = (dir.cos(), dir.sin());
                    let at = |d: f64| (other.pose.x + d * c, other.pose.y + d * s);
                    // Every other vertex is enough to find the distance (the
                    // cups' chords then sag 0.02 mm); the exact gap is
                    // checked below.
                    let coarse: Vec<P2> = ring.iter().step_by(2).copied().collect();
                    let other_coarse: Vec<P2> = other_ring.iter().step_by(2).copied().collect();
                    let gap_at = |d: f64| {
                        let (x, y) = at(d);
                        gap(&world(&coarse, x, y, theta), &other_coarse)
                    };
                    let (mut lo, mut hi) = (0.0, radius + other_radius(other) + 1.0);
                    if gap_at(hi) <= 0.0 {
                        continue;
                    }
                    for _ in 0..24 {
                        let mid = 0.5 * (lo + hi);
                        if gap_at(mid) > 0.0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    // Just clear: a gap well under TOUCH_GAP_MM.
                    let d = hi + 0.2 * TOUCH_GAP_MM;
                    at(d)
                }
                None => (rng.random_range(x0..x1), rng.random_range(y0..y1)),
            };
            if !(x0..=x1).contains(&x) || !(y0..=y1).contains(&y) {
                continue;
            }
            let candidate = world(&ring, x, y, theta);
            let clear = placed.iter().enumerate().all(|(k, (other_part, other))| {
                // Far apart by their bounding circles: clear without the
                // exact gap.
                let centres = (other_part.pose.x - x).hypot(other_part.pose.y - y);
                if Some(k) != against
                    && centres - radius - other_radius(other_part) >= config.min_gap_mm
                {
                    return true;
                }
                // Closer than their inner circles: they (almost surely) overlap.
                if centres < inner_radius(&ring) + inner_radius(part_ring(other_part)) {
                    return false;
                }
                let g = gap(&candidate, other);
                if Some(k) == against {
                    g > 0.0 && g <= TOUCH_GAP_MM
                } else {
                    g >= config.min_gap_mm
                }
            });
            if !clear {
                continue;
            }
            let pose = PartPose::new(x, y, theta);
            let Ok(id) = sim.place_part(part.clone(), pose) else {
                continue;
            };
            found = Some((
                TrayPart {
                    id,
                    part: kind,
                    pose,
                },
                candidate,
            ));
            break;
        }
        let Some(entry) = found else {
            return Err(SimError::InvalidConfig {
                name: "tray",
                reason: format!(
                    "part {} of {} found no place in the area {:?}",
                    placed.len() + 1,
                    config.parts,
                    config.area
                ),
            });
        };
        placed.push(entry);
    }
    let gaps = placed
        .iter()
        .map(|(_, a)| {
            placed
                .iter()
                .map(|(_, b)| if std::ptr::eq(a, b) { 0.0 } else { gap(a, b) })
                .collect()
        })
        .collect();
    Ok(Tray {
        parts: placed.into_iter().map(|(p, _)| p).collect(),
        gaps,
    })
}

fn other_radius(part: &TrayPart) -> f64 {
    part.part.part().outline().radius()
}

fn part_ring(part: &TrayPart) -> &'static [P2] {
    // The library's outlines, built once.
    static RINGS: std::sync::OnceLock<Vec<(LibraryPart, Vec<P2>)>> = std::sync::OnceLock::new();
    let rings = RINGS.get_or_init(|| {
        LibraryPart::ALL
            .iter()
            .map(|&p| (p, p.part().outline().outer().to_vec()))
            .collect()
    });
    rings
        .iter()
        .find(|(p, _)| *p == part.part)
        .map_or(&[], |(_, r)| r.as_slice())
}

/// The distance from the part frame's origin (the centroid) to the nearest
/// edge of its outer ring: no edge crosses the circle that far around the
/// centroid, so when the centroid is material the whole circle is. (For a
/// part whose centroid falls outside its material, two such circles
/// overlapping does not prove the parts do: the quick test then only turns
/// down more poses than it must, never lets an overlap through.)
fn inner_radius(ring: &[P2]) -> f64 {
    ring.iter()
        .zip(ring.iter().cycle().skip(1))
        .map(|(&a, &b)| segment_distance([0.0, 0.0], a, b))
        .fold(f64::INFINITY, f64::min)
}

/// The outer ring of a part at `(x, y, θ)`, in world mm.
fn world(ring: &[P2], x: f64, y: f64, theta: f64) -> Vec<P2> {
    let r = Rigid2::new(x, y, theta);
    ring.iter().map(|&p| r.apply(p)).collect()
}

/// The gap between two outer rings, mm: the least distance from a vertex of
/// either to an edge of the other; 0 (or less) when they overlap.
pub(crate) fn gap(a: &[P2], b: &[P2]) -> f64 {
    if a.iter().any(|&p| inside(b, p)) || b.iter().any(|&p| inside(a, p)) {
        return 0.0;
    }
    let one_way = |a: &[P2], b: &[P2]| {
        a.iter()
            .map(|&p| {
                b.iter()
                    .zip(b.iter().cycle().skip(1))
                    .map(|(&q, &r)| segment_distance(p, q, r))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min)
    };
    one_way(a, b).min(one_way(b, a))
}

fn inside(ring: &[P2], p: P2) -> bool {
    crate::geometry::point_in_ring(ring, p)
}

fn segment_distance(p: P2, a: P2, b: P2) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}
