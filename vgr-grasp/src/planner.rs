//! The planner: quadtree levels (§5.3), candidates evaluated per level
//! (`evaluate`), collision checks in cost order, early stop (§5.2), and the
//! exhaustive reference that evaluates every boundary pixel the same way.

use vgr_vision::BoundaryImage;

use crate::collision::{body_obstacle_pixels, swept_obstacle_pixels, swept_part_pixels};
use crate::config::{MAX_CANDIDATES, MAX_COLLISION_CHECKS, PlannerConfig};
use crate::error::GraspError;
use crate::evaluate::{Context, closing_line_distance, features, to_f64};
use crate::gripper::Gripper;
use crate::obstacles::Obstacles;
use crate::opposite::inward_normal;
use crate::quadtree::{Level, midline_samples};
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
    plan(Context::new(image, centroid, gripper, config)?)
}

/// [`plan_grasp`] with neighbours: a grasp whose fingers' path (from the
/// open jaw in to the contacts, the region the part collision check
/// samples) touches an occupied pixel of `obstacles` is rejected with
/// [`Rejection::Neighbour`], so the plan is the best grasp that clears
/// them, or none (and the rejection counts say the neighbours were why).
///
/// `obstacles` must be the image's size ([`GraspError::ObstacleSize`]);
/// build it from everything in the scene that is not the part, e.g. the
/// other blobs' masks, with a clearance ([`Obstacles::from_mask`]).
///
/// ```
/// use image::{GrayImage, Luma};
/// use vgr_grasp::{Gripper, Obstacles, PlannerConfig, Rejection, plan_grasp, plan_grasp_among};
/// use vgr_vision::{BoundaryImage, encode_orientation};
///
/// // A 24 px square part, graspable along x or along y.
/// let mut img = GrayImage::new(100, 100);
/// for y in 38..62u32 {
///     for x in 38..62u32 {
///         let g = if y == 38 || y == 61 {
///             encode_orientation(std::f32::consts::FRAC_PI_2)
///         } else if x == 38 || x == 61 {
///             encode_orientation(0.0)
///         } else {
///             255
///         };
///         img.put_pixel(x, y, Luma([g]));
///     }
/// }
/// let image = BoundaryImage::from_encoded(img);
/// // Neighbours left and right of it, where fingers closing along x land.
/// let mut neighbours = GrayImage::new(100, 100);
/// for y in 30..70u32 {
///     for x in (20..32u32).chain(68..80) {
///         neighbours.put_pixel(x, y, Luma([255]));
///     }
/// }
/// let obstacles = Obstacles::from_mask(&neighbours, 1);
/// let gripper = Gripper::new(5.0, 40.0, 6.0, 6.0);
/// let config = PlannerConfig::default();
/// let report = plan_grasp_among(&image, (49.5, 49.5), &gripper, &config, &obstacles)?;
/// let grasp = report.grasp.expect("the y direction is free");
/// // The grasp closes along y (its angle folds to −π/2).
/// assert!((grasp.angle.abs() - std::f64::consts::FRAC_PI_2).abs() < 0.1);
/// assert!(report.rejections().neighbour > 0);
/// # Ok::<(), vgr_grasp::GraspError>(())
/// ```
pub fn plan_grasp_among(
    image: &BoundaryImage,
    centroid: (f64, f64),
    gripper: &Gripper,
    config: &PlannerConfig,
    obstacles: &Obstacles,
) -> Result<PlanReport, GraspError> {
    plan(Context::new(image, centroid, gripper, config)?.with_obstacles(obstacles)?)
}

fn plan(ctx: Context<'_>) -> Result<PlanReport, GraspError> {
    let config = &ctx.config;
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
            collision_checks: 0,
        };
        'windows: for w in lv.windows() {
            stats.boundary_windows += 1;
            for p in midline_samples(&ctx.raster, &w).into_iter().flatten() {
                if !run.budget_left() {
                    break 'windows;
                }
                stats.candidates += 1;
                if let Some(why) = run.evaluate(&ctx, p, w.normals.std_dev(), level) {
                    stats.rejections.add(why);
                }
            }
        }
        run.resolve(&ctx, &mut stats);
        run.levels.push(stats);
        if (config.early_stop && run.has_acceptable()) || run.work_limited {
            break;
        }
        parent = Some(lv);
    }
    // A plan that already reached a work cap has no budget to refine.
    if config.refine && !run.work_limited {
        run.refine(&ctx);
    }
    Ok(run.finish())
}

/// The quality reference: evaluates every boundary pixel as the first contact,
/// with the same features, checks and cost as [`plan_grasp`], each pixel's
/// curvature taken from its least-spread window over levels `1..=max_level`
/// (every other feature depends on the contacts alone), so no plan of
/// [`plan_grasp`] is ever better: its candidates are a subset, each costed
/// with one of those windows. The report has one [`LevelStats`] entry (level
/// `max_level`); `early_stop` and `refine` are ignored, and so are the work
/// caps: its work grows with the boundary (about a microsecond a pixel).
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
    // The reference evaluates everything, whatever it costs.
    run.capped = false;
    // The finest level's windows, kept or not (every pixel is evaluated).
    let finest = Level::build(&ctx.set, &ctx.table, config.max_level, 0.0, None);
    let spreads = least_spreads(&ctx);
    let mut stats = LevelStats {
        level: config.max_level,
        windows: (finest.n * finest.n) as usize,
        boundary_windows: finest.windows().count(),
        candidates: 0,
        rejections: Rejections::default(),
        best_cost: None,
        collision_checks: 0,
    };
    for (p, &(spread, level)) in ctx.set.pixels.iter().zip(&spreads) {
        stats.candidates += 1;
        if let Some(why) = run.evaluate(&ctx, (p.x, p.y), spread, level) {
            stats.rejections.add(why);
        }
    }
    run.resolve(&ctx, &mut stats);
    run.levels.push(stats);
    Ok(run.finish())
}

/// For each boundary pixel (in `ctx.set` order), the least spread of the
/// windows holding it over levels `1..=max_level`, and that level: with
/// every other feature independent of the level, the pixel's best cost is
/// the one with this window.
fn least_spreads(ctx: &Context<'_>) -> Vec<(f64, u8)> {
    let mut least = vec![(f64::INFINITY, 1u8); ctx.set.pixels.len()];
    for level in 1..=ctx.config.max_level {
        let lv = Level::build(&ctx.set, &ctx.table, level, 0.0, None);
        // One spread per window, not per pixel: windows hold many pixels.
        let spreads = lv.spreads();
        for (p, best) in ctx.set.pixels.iter().zip(least.iter_mut()) {
            let spread = spreads[lv.window_index(&ctx.set, p.x, p.y)];
            if spread < best.0 {
                *best = (spread, level);
            }
        }
    }
    least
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
    /// Candidates evaluated and collision checks run so far (the work caps).
    evaluated: usize,
    checks: usize,
    work_limited: bool,
    /// Whether the caps apply (not to the exhaustive reference).
    capped: bool,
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
            evaluated: 0,
            checks: 0,
            work_limited: false,
            capped: true,
        }
    }

    /// True while the plan may evaluate another candidate; marks the plan
    /// work-limited when it may not.
    fn budget_left(&mut self) -> bool {
        if self.capped && self.evaluated >= MAX_CANDIDATES {
            self.work_limited = true;
        }
        !self.work_limited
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
            work_limited: self.work_limited,
        }
    }

    /// Evaluates the candidate contact `p` of window `w` (§5.4) up to the
    /// collision check, returning the rejection if any; a candidate that
    /// passes is queued for [`Run::resolve`].
    fn evaluate(
        &mut self,
        ctx: &Context<'_>,
        p: (i32, i32),
        spread: f64,
        level: u8,
    ) -> Option<Rejection> {
        self.evaluate_below(ctx, p, spread, level, f64::INFINITY)
    }

    /// [`Run::evaluate`], dropping without a rejection a candidate that
    /// provably costs at least `bound`.
    fn evaluate_below(
        &mut self,
        ctx: &Context<'_>,
        p: (i32, i32),
        spread: f64,
        level: u8,
        bound: f64,
    ) -> Option<Rejection> {
        self.evaluated += 1;
        let (outcome, p2) = match features(ctx, p, spread, level, bound) {
            Ok(grasp) => {
                self.pending.push((grasp, self.samples.len()));
                (None, Some(grasp.p2))
            }
            Err((why, p2)) => (why, p2.map(to_f64)),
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
        let mut mark = |run: &mut Run, sample: usize, why: Rejection| {
            stats.rejections.add(why);
            if let Some(s) = run.samples.get_mut(sample).filter(|_| run.record) {
                s.rejection = Some(why);
            }
        };
        let mut queue = pending.drain(..);
        for (grasp, sample) in queue.by_ref() {
            let cost = grasp.cost;
            let improves_best = self.best.is_none_or(|g| cost < g.cost);
            let enters_ranked = cost <= self.accept_cost
                && (self.ranked.len() < self.max_ranked
                    || self.ranked.last().is_some_and(|g| cost < g.cost));
            if !(improves_best || enters_ranked) {
                // Costs only grow from here and the bars only tighten.
                if cost > self.accept_cost {
                    mark(self, sample, Rejection::AboveAcceptCost);
                }
                break;
            }
            if self.capped && self.checks >= MAX_COLLISION_CHECKS {
                self.work_limited = true;
                break;
            }
            self.checks += 1;
            stats.collision_checks += 1;
            let tolerance = ctx.config.collision_tolerance;
            let part_box = (ctx.set.left, ctx.set.top, ctx.set.right, ctx.set.bottom);
            let swept = swept_part_pixels(
                &ctx.raster,
                grasp.p1,
                grasp.p2,
                &ctx.gripper,
                tolerance,
                part_box,
                grasp.opening,
            );
            if swept > tolerance {
                mark(self, sample, Rejection::Collision);
                continue;
            }
            if let Some(obstacles) = ctx.obstacles {
                // Any neighbour pixel under a finger's path (or the body,
                // when the obstacles carry it) is a hit: the obstacles'
                // clearance is the tolerance.
                let hit = swept_obstacle_pixels(
                    obstacles,
                    grasp.p1,
                    grasp.p2,
                    &ctx.gripper,
                    0,
                    grasp.opening,
                ) + body_obstacle_pixels(obstacles, grasp.p1, grasp.p2, 0);
                if hit > 0 {
                    mark(self, sample, Rejection::Neighbour);
                    continue;
                }
            }
            if improves_best {
                self.best = Some(grasp);
            }
            if enters_ranked {
                self.insert_ranked(grasp);
            } else {
                // Collision-free, the best so far, but not acceptable.
                mark(self, sample, Rejection::AboveAcceptCost);
            }
        }
        // The rest were never checked: those above the acceptance cost are
        // rejected for it whatever their collision.
        for (grasp, sample) in queue {
            if grasp.cost > self.accept_cost {
                mark(self, sample, Rejection::AboveAcceptCost);
            }
        }
        self.pending = pending;
        stats.best_cost = self.best.map(|g| g.cost);
    }

    /// The cost a refinement candidate has to beat: the best acceptable
    /// grasp's, or `accept_cost` while there is none. (The ranked retries
    /// are the levels' and the improvements found; the refinement does not
    /// look for more alternatives, which would keep the bar at
    /// `accept_cost` and prune nothing.)
    fn bar(&self) -> f64 {
        self.ranked.first().map_or(self.accept_cost, |g| g.cost)
    }

    /// The refinement (see [`PlannerConfig::refine`]): every boundary pixel
    /// as the first contact, by branch and bound against the bar (the best
    /// acceptable cost so far). Every cost term is non-negative, so each
    /// term computed bounds a candidate's cost from below: the centre
    /// distance of its closing line (known before the opposite search), then
    /// the spread of p1's normals, then the parallelism; a candidate whose
    /// bound reaches the bar is dropped there, before its costlier checks.
    /// The pixels are visited in order of that centre distance, so good
    /// grasps come early, each improvement (collision-checked at once)
    /// lowers the bar, and the loop ends at the first pixel whose centre
    /// distance alone reaches it. The best acceptable grasp is the
    /// exhaustive plan's. Its work is reported as one more [`LevelStats`]
    /// entry, level 0.
    fn refine(&mut self, ctx: &Context<'_>) {
        let mut stats = LevelStats {
            level: 0,
            windows: 0,
            boundary_windows: 0,
            candidates: 0,
            rejections: Rejections::default(),
            best_cost: None,
            collision_checks: 0,
        };
        let spreads = least_spreads(ctx);
        // (centre distance, pixel, (least spread, its level)).
        type Visit = (f64, (i32, i32), (f64, u8));
        let mut order: Vec<Visit> = ctx
            .set
            .pixels
            .iter()
            .zip(spreads)
            .filter_map(|(p, spread)| {
                let p = (p.x, p.y);
                let d = inward_normal(&ctx.raster, p, ctx.normal(p))?;
                Some((closing_line_distance(ctx.centroid, p, d), p, spread))
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let scale = ctx.config.center_weight / ctx.radius;
        for (distance, p, (spread, level)) in order {
            // A hair above the bar, so that a tie at the bar still counts.
            let bound = self.bar() + 1e-12;
            if scale * distance >= bound || !self.budget_left() {
                break;
            }
            stats.candidates += 1;
            if let Some(why) = self.evaluate_below(ctx, p, spread, level, bound) {
                stats.rejections.add(why);
            }
            if !self.pending.is_empty() {
                self.resolve(ctx, &mut stats);
            }
        }
        self.levels.push(stats);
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
