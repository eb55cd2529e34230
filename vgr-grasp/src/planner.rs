//! The planner: quadtree levels (§5.3), node evaluation with early rejection
//! (§5.4, in the pseudocode's order), early stop (§5.2), and the exhaustive
//! reference that evaluates every boundary pixel the same way.

use std::f64::consts::{FRAC_PI_2, PI};

use vgr_vision::BoundaryImage;

use crate::collision::swept_part_pixels;
use crate::config::PlannerConfig;
use crate::error::GraspError;
use crate::gripper::Gripper;
use crate::opposite::{Opposite, find_opposite, inward_normal, snap_to_boundary};
use crate::quadtree::{BoundarySet, Level, Window, midline_samples};
use crate::raster::{AxialSum, OrientationTable, Raster};
use crate::report::{Grasp, LevelStats, PlanReport, Rejection, Rejections, Sample};

/// Plans a two-finger grasp on `image` (thesis §5).
///
/// `centroid` is the part's centre of area (u, v) px, e.g. the blob centroid
/// from `vgr_vision`. The planner expands a quadtree over the part level by
/// level; at each level every kept window's midline crossings are evaluated
/// (curvature, centre distance, opposite contact, parallelism, width, cost, and
/// for a candidate that could enter the result the collision check). With
/// `early_stop` it returns after the first level whose best grasp costs at
/// most `accept_cost`.
///
/// Errors only for bad input (invalid gripper or config, non-finite centroid,
/// an image under 3×3, no boundary pixel). Finding no acceptable grasp is not
/// an error: the report has `grasp: None` and says why in its rejection counts.
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_grasp::{Gripper, PlannerConfig, plan_grasp};
/// use vgr_vision::{BoundaryImage, encode_orientation};
///
/// // A 40×24 bar: top/bottom edges have vertical normals, left/right
/// // horizontal ones.
/// let mut img = GrayImage::new(80, 60);
/// for y in 18..42u32 {
///     for x in 20..60u32 {
///         let g = if y == 18 || y == 41 {
///             encode_orientation(std::f32::consts::FRAC_PI_2)
///         } else if x == 20 || x == 59 {
///             encode_orientation(0.0)
///         } else {
///             255
///         };
///         img.put_pixel(x, y, Luma([g]));
///     }
/// }
/// let image = BoundaryImage::from_encoded(img);
/// let gripper = Gripper::new(5.0, 35.0, 6.0, 6.0);
/// let report = plan_grasp(&image, (39.5, 29.5), &gripper, &PlannerConfig::default())?;
/// let grasp = report.grasp.expect("the bar is graspable across its width");
/// // Only the 23-px short way fits in a 35-px jaw: a vertical line, whose
/// // angle folds to −π/2.
/// assert!((grasp.width - 23.0).abs() < 1.0);
/// assert!((grasp.angle + std::f64::consts::FRAC_PI_2).abs() < 0.05);
/// // The retries for the sorting cell, best first.
/// assert_eq!(report.ranked.first(), report.grasp.as_ref());
/// # Ok::<(), vgr_grasp::GraspError>(())
/// ```
pub fn plan_grasp(
    image: &BoundaryImage,
    centroid: (f64, f64),
    gripper: &Gripper,
    config: &PlannerConfig,
) -> Result<PlanReport, GraspError> {
    let ctx = Context::new(image, centroid, gripper, config)?;
    let mut run = Run::new(config);
    let mut parent: Option<Level> = None;
    for level in 1..=config.max_level {
        let lv = Level::build(
            &ctx.set,
            &ctx.table,
            level,
            config.min_occupancy,
            parent.as_ref(),
        );
        let mut stats = LevelStats {
            level,
            windows: lv.examined(parent.as_ref()),
            boundary_windows: 0,
            candidates: 0,
            rejections: Rejections::default(),
            best_cost: None,
        };
        for w in lv.windows() {
            stats.boundary_windows += 1;
            for p in midline_samples(&ctx.raster, &w).into_iter().flatten() {
                stats.candidates += 1;
                if let Some(why) = run.evaluate(&ctx, p, &w, level) {
                    stats.rejections.add(why);
                }
            }
        }
        run.resolve(&ctx, &mut stats);
        run.levels.push(stats);
        if config.early_stop && run.has_acceptable() {
            break;
        }
        parent = Some(lv);
    }
    Ok(run.finish())
}

/// The quality reference: evaluates every boundary pixel as the first contact,
/// with the same features, checks and cost as [`plan_grasp`], the curvature
/// taken from the pixel's window at `max_level`. The report has one
/// [`LevelStats`] entry (level `max_level`); `early_stop` is ignored.
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_grasp::{Gripper, PlannerConfig, plan_exhaustive, plan_grasp};
/// use vgr_vision::{BoundaryImage, encode_orientation};
///
/// let mut img = GrayImage::new(64, 64);
/// for y in 12..52u32 {
///     for x in 12..52u32 {
///         let g = if y == 12 || y == 51 {
///             encode_orientation(std::f32::consts::FRAC_PI_2)
///         } else if x == 12 || x == 51 {
///             encode_orientation(0.0)
///         } else {
///             255
///         };
///         img.put_pixel(x, y, Luma([g]));
///     }
/// }
/// let image = BoundaryImage::from_encoded(img);
/// let gripper = Gripper::new(5.0, 50.0, 6.0, 6.0);
/// let config = PlannerConfig::default();
/// let best = plan_exhaustive(&image, (31.5, 31.5), &gripper, &config)?;
/// let quick = plan_grasp(&image, (31.5, 31.5), &gripper, &config)?;
/// // The reference is never worse than the sampled plan.
/// assert!(best.grasp.unwrap().cost <= quick.grasp.unwrap().cost + 1e-12);
/// # Ok::<(), vgr_grasp::GraspError>(())
/// ```
pub fn plan_exhaustive(
    image: &BoundaryImage,
    centroid: (f64, f64),
    gripper: &Gripper,
    config: &PlannerConfig,
) -> Result<PlanReport, GraspError> {
    let ctx = Context::new(image, centroid, gripper, config)?;
    let mut run = Run::new(config);
    // The finest level's windows, kept or not (every pixel is evaluated).
    let finest = Level::build(&ctx.set, &ctx.table, config.max_level, 0.0, None);
    let mut stats = LevelStats {
        level: config.max_level,
        windows: (finest.n * finest.n) as usize,
        boundary_windows: finest.windows().count(),
        candidates: 0,
        rejections: Rejections::default(),
        best_cost: None,
    };
    for p in &ctx.set.pixels {
        let w = finest.window_of(&ctx.set, p.x, p.y);
        stats.candidates += 1;
        if let Some(why) = run.evaluate(&ctx, (p.x, p.y), &w, config.max_level) {
            stats.rejections.add(why);
        }
    }
    run.resolve(&ctx, &mut stats);
    run.levels.push(stats);
    Ok(run.finish())
}

/// Everything fixed for one plan.
struct Context<'a> {
    raster: Raster<'a>,
    table: OrientationTable,
    set: BoundarySet,
    centroid: (f64, f64),
    gripper: Gripper,
    config: PlannerConfig,
    /// Centre-distance scale: half the part's bounding-box diagonal, px.
    radius: f64,
    friction_angle: f64,
}

impl<'a> Context<'a> {
    fn new(
        image: &'a BoundaryImage,
        centroid: (f64, f64),
        gripper: &Gripper,
        config: &PlannerConfig,
    ) -> Result<Self, GraspError> {
        gripper.validate()?;
        config.validate()?;
        if !(centroid.0.is_finite() && centroid.1.is_finite()) {
            return Err(GraspError::InvalidCentroid {
                u: centroid.0,
                v: centroid.1,
            });
        }
        let (width, height) = (image.width(), image.height());
        let too_big = i32::try_from(width).is_err() || i32::try_from(height).is_err();
        if width < 3 || height < 3 || too_big {
            return Err(GraspError::ImageTooSmall { width, height });
        }
        let raster = Raster::new(image);
        let set = BoundarySet::collect(&raster).ok_or(GraspError::NoBoundary)?;
        Ok(Self {
            radius: set.half_diagonal(),
            raster,
            table: OrientationTable::new(),
            set,
            centroid,
            gripper: *gripper,
            config: *config,
            friction_angle: config.friction_angle(),
        })
    }

    /// The normal orientation at a boundary pixel, rad in `[0, π)`: the axial
    /// mean over the boundary pixels of its 3×3 neighbourhood, which steadies
    /// the per-pixel value (a one-degree error moves the line 1.7 px at
    /// 100 px); the pixel's own value if the mean is undefined.
    fn normal(&self, p: (i32, i32)) -> f64 {
        let mut sum = AxialSum::default();
        for y in p.1 - 1..=p.1 + 1 {
            for x in p.0 - 1..=p.0 + 1 {
                let g = self.raster.get(x, y);
                if crate::raster::is_boundary_level(g) {
                    sum.add(&self.table, g);
                }
            }
        }
        sum.mean()
            .unwrap_or(self.table.angle[usize::from(self.raster.get(p.0, p.1))])
    }
}

/// The mutable state of a plan: best grasp, ranked list, samples, stats.
struct Run {
    best: Option<Grasp>,
    ranked: Vec<Grasp>,
    samples: Vec<Sample>,
    levels: Vec<LevelStats>,
    /// Candidates of the current level that passed every check but the
    /// collision one, with their sample index.
    pending: Vec<(Grasp, usize)>,
    accept_cost: f64,
    max_ranked: usize,
    record: bool,
}

impl Run {
    fn new(config: &PlannerConfig) -> Self {
        Self {
            best: None,
            ranked: Vec::new(),
            samples: Vec::new(),
            levels: Vec::new(),
            pending: Vec::new(),
            accept_cost: config.accept_cost,
            max_ranked: config.max_ranked,
            record: config.record_samples,
        }
    }

    fn has_acceptable(&self) -> bool {
        !self.ranked.is_empty()
    }

    fn finish(self) -> PlanReport {
        PlanReport {
            grasp: self.ranked.first().copied(),
            ranked: self.ranked,
            best: self.best,
            levels: self.levels,
            samples: self.samples,
        }
    }

    /// Evaluates the candidate contact `p` of window `w` (§5.4) up to the
    /// collision check, returning the rejection if any; a candidate that
    /// passes is queued for [`Run::resolve`].
    fn evaluate(
        &mut self,
        ctx: &Context<'_>,
        p: (i32, i32),
        w: &Window,
        level: u8,
    ) -> Option<Rejection> {
        let (outcome, p2) = match features(ctx, p, w, level) {
            Ok(grasp) => {
                self.pending.push((grasp, self.samples.len()));
                (None, Some(grasp.p2))
            }
            Err((why, p2)) => (Some(why), p2.map(to_f64)),
        };
        if self.record {
            self.samples.push(Sample {
                p1: to_f64(p),
                p2,
                level,
                cost: self
                    .pending
                    .last()
                    .filter(|_| outcome.is_none())
                    .map(|g| g.0.cost),
                rejection: outcome,
            });
        }
        outcome
    }

    /// The collision check (§5.5) of the level's queued candidates, cheapest
    /// first, on each one that would become the best or enter the ranked list
    /// — the thesis checks "only a new best", and visiting in cost order
    /// gives the same winner (the lowest-cost collision-free candidate, ties
    /// to the earliest sampled) with the fewest checks.
    fn resolve(&mut self, ctx: &Context<'_>, stats: &mut LevelStats) {
        let mut pending = std::mem::take(&mut self.pending);
        pending.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        for (grasp, sample) in pending.drain(..) {
            let cost = grasp.cost;
            let improves_best = self.best.is_none_or(|g| cost < g.cost);
            let enters_ranked = cost <= self.accept_cost
                && (self.ranked.len() < self.max_ranked
                    || self.ranked.last().is_some_and(|g| cost < g.cost));
            if !(improves_best || enters_ranked) {
                // Costs only grow from here and the bars only tighten.
                break;
            }
            let tolerance = ctx.config.collision_tolerance;
            if swept_part_pixels(&ctx.raster, grasp.p1, grasp.p2, &ctx.gripper, tolerance)
                > tolerance
            {
                stats.rejections.add(Rejection::Collision);
                if let Some(s) = self.samples.get_mut(sample).filter(|_| self.record) {
                    s.rejection = Some(Rejection::Collision);
                }
                continue;
            }
            if improves_best {
                self.best = Some(grasp);
            }
            if enters_ranked {
                self.insert_ranked(grasp);
            }
        }
        self.pending = pending;
        stats.best_cost = self.best.map(|g| g.cost);
    }

    /// Inserts in cost order (stable: equal costs keep discovery order),
    /// dropping near-duplicates of a better entry and trimming to size.
    fn insert_ranked(&mut self, g: Grasp) {
        let same = |h: &Grasp| {
            let near =
                |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) <= 4.0;
            (near(g.p1, h.p1) && near(g.p2, h.p2)) || (near(g.p1, h.p2) && near(g.p2, h.p1))
        };
        if let Some(i) = self.ranked.iter().position(same) {
            if self.ranked[i].cost <= g.cost {
                return;
            }
            self.ranked.remove(i);
        }
        let at = self.ranked.partition_point(|h| h.cost <= g.cost);
        self.ranked.insert(at, g);
        self.ranked.truncate(self.max_ranked);
    }
}

type Dropped = (Rejection, Option<(i32, i32)>);

/// The features of a candidate in the pseudocode's order, each able to
/// reject it: the grasp it would be, or why not (with the opposite contact
/// when the search got that far).
fn features(ctx: &Context<'_>, p1: (i32, i32), w: &Window, level: u8) -> Result<Grasp, Dropped> {
    let cfg = &ctx.config;
    // 1. Curvature of the window: the cheap test that drops most.
    let curvature = w.normals.std_dev();
    if curvature > cfg.max_curvature {
        return Err((Rejection::Curvature, None));
    }
    // 2. Opposite contact along the inward normal. (The pseudocode takes the
    // centre distance first; it rejects nothing, so it is computed below on
    // the final line p1–p2.)
    let n1 = ctx.normal(p1);
    let Some(d) = inward_normal(&ctx.raster, p1, n1) else {
        return Err((Rejection::NoOpposite, None));
    };
    // Look for the first exit a little past the opening: anything beyond is
    // too wide whatever it is.
    let limit = (ctx.gripper.max_opening.ceil() as i32).saturating_add(2);
    let q = match find_opposite(&ctx.raster, p1, d, limit) {
        Opposite::Contact(q) => q,
        Opposite::BeyondLimit(q) => return Err((Rejection::TooWide, Some(q))),
    };
    let Some(p2) = snap_to_boundary(&ctx.raster, p1, d, q) else {
        return Err((Rejection::NoOpposite, Some(q)));
    };
    // 3. Width against the gripper.
    let (a, b) = (to_f64(p1), to_f64(p2));
    let width = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    if width > ctx.gripper.max_opening {
        return Err((Rejection::TooWide, Some(p2)));
    }
    if width < ctx.gripper.min_opening || width == 0.0 {
        return Err((Rejection::TooNarrow, Some(p2)));
    }
    // 4. Parallelism, centre distance, cost (Eq. 29).
    let n2 = ctx.normal(p2);
    let parallelism = axial_difference(n1, n2);
    let axis = ((b.0 - a.0) / width, (b.1 - a.1) / width);
    let center_distance = ((ctx.centroid.0 - a.0) * axis.1 - (ctx.centroid.1 - a.1) * axis.0).abs();
    let cost = cfg.curvature_weight * curvature / cfg.max_curvature
        + cfg.parallelism_weight * parallelism / ctx.friction_angle
        + cfg.center_weight * center_distance / ctx.radius;
    let line = axis.1.atan2(axis.0);
    Ok(Grasp {
        p1: a,
        p2: b,
        center: ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0),
        angle: fold_angle(line),
        width,
        cost,
        curvature,
        parallelism,
        center_distance,
        level,
        force_closure: axial_difference(line, n1) <= ctx.friction_angle
            && axial_difference(line, n2) <= ctx.friction_angle,
    })
}

fn to_f64(p: (i32, i32)) -> (f64, f64) {
    (f64::from(p.0), f64::from(p.1))
}

/// Angle between two axial directions (mod π), in `[0, π/2]`.
fn axial_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(PI);
    d.min(PI - d)
}

/// Folds an angle modulo π into `[−π/2, π/2)`.
fn fold_angle(a: f64) -> f64 {
    let f = (a + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;
    // rem_euclid can round up to exactly π for tiny negative inputs.
    if f >= FRAC_PI_2 { f - PI } else { f }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_helpers() {
        assert!((axial_difference(0.1, PI - 0.1) - 0.2).abs() < 1e-12);
        assert!((axial_difference(0.0, FRAC_PI_2) - FRAC_PI_2).abs() < 1e-12);
        assert!((fold_angle(PI) - 0.0).abs() < 1e-12);
        assert!((fold_angle(FRAC_PI_2) + FRAC_PI_2).abs() < 1e-12);
        assert!((fold_angle(-3.0 * FRAC_PI_2 + 0.1) - (-FRAC_PI_2 + 0.1)).abs() < 1e-9);
        for i in -100..100 {
            let f = fold_angle(f64::from(i) * 0.1);
            assert!((-FRAC_PI_2..FRAC_PI_2).contains(&f), "{f}");
        }
    }
}
