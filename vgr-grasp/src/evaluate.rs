//! Node evaluation (§5.4): the features of one candidate contact in the
//! pseudocode's order, each able to reject it, and the fixed context of a plan
//! they read.

use std::f64::consts::{FRAC_PI_2, PI};

use vgr_vision::BoundaryImage;

use crate::config::PlannerConfig;
use crate::error::GraspError;
use crate::gripper::Gripper;
use crate::obstacles::Obstacles;
use crate::opposite::{Opposite, Ray, find_opposite, inward_normal, snap_to_boundary};
use crate::quadtree::BoundarySet;
use crate::raster::{AxialSum, OrientationTable, Raster};
use crate::report::{Grasp, Rejection};

/// Everything fixed for one plan.
pub(crate) struct Context<'a> {
    pub raster: Raster<'a>,
    pub table: OrientationTable,
    pub set: BoundarySet,
    pub centroid: (f64, f64),
    pub gripper: Gripper,
    pub config: PlannerConfig,
    /// Centre-distance scale: half the part's bounding-box diagonal, px.
    pub radius: f64,
    pub friction_angle: f64,
    /// The neighbours no finger may touch.
    pub obstacles: Option<&'a Obstacles>,
}

impl<'a> Context<'a> {
    pub fn new(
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
            obstacles: None,
        })
    }

    /// Plans among `obstacles`, which must be the image's size.
    pub fn with_obstacles(mut self, obstacles: &'a Obstacles) -> Result<Self, GraspError> {
        let image = (self.raster.width as u32, self.raster.height as u32);
        if obstacles.dimensions() != image {
            return Err(GraspError::ObstacleSize {
                obstacles: obstacles.dimensions(),
                image,
            });
        }
        self.obstacles = Some(obstacles);
        Ok(self)
    }

    /// The normal axis at a boundary pixel, as a unit vector (its sign is
    /// arbitrary: the axis is mod π): the axial mean over the boundary
    /// pixels of its 3×3 neighbourhood, which steadies the per-pixel value
    /// (a one-degree error moves the line 1.7 px at 100 px); the pixel's own
    /// value if the mean is undefined. Found from the doubled-angle mean by
    /// the half-angle formulas, without trigonometric calls (this runs for
    /// every candidate).
    pub(crate) fn normal(&self, p: (i32, i32)) -> (f64, f64) {
        let mut sum = AxialSum::default();
        for y in p.1 - 1..=p.1 + 1 {
            for x in p.0 - 1..=p.0 + 1 {
                let g = self.raster.get(x, y);
                if crate::raster::is_boundary_level(g) {
                    sum.add(&self.table, g);
                }
            }
        }
        let r = (sum.cos2 * sum.cos2 + sum.sin2 * sum.sin2).sqrt();
        if sum.n == 0 || r < 1e-9 * f64::from(sum.n) {
            let theta = self.table.angle[usize::from(self.raster.get(p.0, p.1))];
            return (theta.cos(), theta.sin());
        }
        let (c2, s2) = (sum.cos2 / r, sum.sin2 / r);
        // θ in [0, π): sin θ ≥ 0, and cos θ has the sign of sin 2θ.
        let sin = ((1.0 - c2) / 2.0).max(0.0).sqrt();
        let cos = ((1.0 + c2) / 2.0).max(0.0).sqrt();
        (if s2 < 0.0 { -cos } else { cos }, sin)
    }
}

/// How far around a contact its normal cone reaches, px: the boundary
/// pixels within this (Chebyshev) distance give the spread that refuses a
/// vertex and the normals the friction cone must hold. As far as the
/// boundary image sums gradients into each normal (its default
/// `normal_radius`), so a vertex that smoothing rounds still shows.
pub(crate) const CONE_RADIUS: i32 = 4;

impl Context<'_> {
    /// The normal cone at contact `p`: the coded normals of the boundary
    /// pixels within [`CONE_RADIUS`] and their axial statistics. On an edge
    /// the normals agree; at a vertex they span both edges (the 3×3 mean
    /// there points along the bisector, which hides the vertex).
    fn cone(&self, p: (i32, i32)) -> Cone {
        let mut cone = Cone::default();
        for y in p.1 - CONE_RADIUS..=p.1 + CONE_RADIUS {
            for x in p.0 - CONE_RADIUS..=p.0 + CONE_RADIUS {
                let g = self.raster.get(x, y);
                if crate::raster::is_boundary_level(g) {
                    cone.sum.add(&self.table, g);
                    cone.levels[cone.n] = g;
                    cone.n += 1;
                }
            }
        }
        cone
    }

    /// The largest angle between a normal of `cone` and the axial direction
    /// `line`, rad in `[0, π/2]`.
    fn worst_angle(&self, cone: &Cone, line: f64) -> f64 {
        // Axial angles compare as doubled angles: cos 2(θ − line) is the dot
        // product of the doubled unit vectors, smallest for the worst normal.
        let (sin2l, cos2l) = (2.0 * line).sin_cos();
        let worst_dot = cone.levels[..cone.n]
            .iter()
            .map(|&g| {
                self.table.cos2[usize::from(g)] * cos2l + self.table.sin2[usize::from(g)] * sin2l
            })
            .fold(1.0f64, f64::min);
        worst_dot.clamp(-1.0, 1.0).acos() / 2.0
    }
}

/// The normals around a contact (see [`Context::cone`]).
struct Cone {
    sum: AxialSum,
    levels: [u8; CONE_PIXELS],
    n: usize,
}

/// Pixels in a cone's square.
const CONE_PIXELS: usize = ((2 * CONE_RADIUS + 1) * (2 * CONE_RADIUS + 1)) as usize;

impl Default for Cone {
    fn default() -> Self {
        Self {
            sum: AxialSum::default(),
            levels: [0; CONE_PIXELS],
            n: 0,
        }
    }
}

/// Why a candidate gave no grasp: its rejection (`None`: pruned, it could
/// not have cost less than the bound), and the opposite contact when the
/// search got that far.
pub(crate) type Dropped = (Option<Rejection>, Option<(i32, i32)>);

/// The features of a candidate in the pseudocode's order, each able to
/// reject it: the grasp it would be, or why not (with the opposite contact
/// when the search got that far).
///
/// `spread` is the curvature of the thesis (§5.4): the spread of the
/// normals in the quadtree window that sampled `p1` at `level`, its first,
/// cheap test and the cost's curvature term. It favours contacts on long,
/// straight stretches, at the window's scale (which is also where people
/// grasp: on the Cornell scenes it beats a contact-local spread by 9
/// points). Every other feature depends on the contacts alone, so a pixel's
/// best cost is the one with its least-spread window over the levels: what
/// the exhaustive reference and the refinement evaluate.
///
/// `bound`: a candidate that provably costs at least this much is dropped
/// as soon as that is known (pass ∞ to evaluate everything).
pub(crate) fn features(
    ctx: &Context<'_>,
    p1: (i32, i32),
    spread: f64,
    level: u8,
    bound: f64,
) -> Result<Grasp, Dropped> {
    let reject = |why: Rejection, p2: Option<(i32, i32)>| Err((Some(why), p2));
    let cfg = &ctx.config;
    // 1. Curvature of the window: the cheap test that drops most.
    if spread > cfg.max_curvature {
        return reject(Rejection::Curvature, None);
    }
    let curvature_term = cfg.curvature_weight * spread / cfg.max_curvature;
    // 2. Opposite contact along the inward normal, after the centre distance
    // (the pseudocode's order), which here bounds the cost before the
    // search.
    let n1 = ctx.normal(p1);
    let Some(d) = inward_normal(&ctx.raster, p1, n1) else {
        return reject(Rejection::NoOpposite, None);
    };
    // The centre distance is measured to the closing line, the inward normal
    // through p1 (the final contacts lie on it up to a pixel's rounding), so
    // it is known before the opposite search and bounds the cost from below:
    // every cost term is non-negative.
    let center_distance = closing_line_distance(ctx.centroid, p1, d);
    let center_term = cfg.center_weight * center_distance / ctx.radius;
    if curvature_term + center_term >= bound {
        return Err((None, None));
    }
    // p1's normal cone: a vertex (its normals spread like a curvy window's)
    // is refused.
    let cone1 = ctx.cone(p1);
    if cone1.sum.std_dev() > cfg.max_curvature {
        return reject(Rejection::Curvature, None);
    }
    // Look for the first exit a little past the opening: anything beyond is
    // too wide whatever it is.
    let limit = (ctx.gripper.max_opening.ceil() as i32).saturating_add(2);
    let q = match find_opposite(&ctx.raster, p1, d, limit) {
        Opposite::Contact(q) => q,
        Opposite::BeyondLimit(q) => return reject(Rejection::TooWide, Some(q)),
    };
    let Some(p2) = snap_to_boundary(&ctx.raster, p1, d, q) else {
        return reject(Rejection::NoOpposite, Some(q));
    };
    // 3. Width against the gripper.
    let (a, b) = (to_f64(p1), to_f64(p2));
    let width = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    if width > ctx.gripper.max_opening {
        return reject(Rejection::TooWide, Some(p2));
    }
    if width < ctx.gripper.min_opening || width == 0.0 {
        return reject(Rejection::TooNarrow, Some(p2));
    }
    let axis = ((b.0 - a.0) / width, (b.1 - a.1) / width);
    // With the parallelism term (two 3×3 normals) the bound tightens before
    // the normal cones are read.
    let n2 = ctx.normal(p2);
    // The angle between the two normal axes, in [0, π/2].
    let parallelism = (n1.0 * n2.0 + n1.1 * n2.1).abs().min(1.0).acos();
    let lower =
        curvature_term + center_term + cfg.parallelism_weight * parallelism / ctx.friction_angle;
    if lower >= bound {
        return Err((None, Some(p2)));
    }
    // Snapping may move p2 off the searched ray: the segment between the
    // final contacts must itself stay inside the part.
    if !segment_inside(&ctx.raster, p1, p2) {
        return reject(Rejection::NoOpposite, Some(p2));
    }
    // 4. Both contacts' normal cones: no vertex, and the line inside every
    // normal's friction cone.
    let line = axis.1.atan2(axis.0);
    let cone2 = ctx.cone(p2);
    if cone2.sum.std_dev() > cfg.max_curvature {
        return reject(Rejection::Curvature, Some(p2));
    }
    let worst = ctx
        .worst_angle(&cone1, line)
        .max(ctx.worst_angle(&cone2, line));
    if worst > ctx.friction_angle {
        return reject(Rejection::NoForceClosure, Some(p2));
    }
    // 5. The cost (Eq. 29).
    let cost = lower;
    Ok(Grasp {
        p1: a,
        p2: b,
        center: ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0),
        angle: fold_angle(line),
        width,
        cost,
        curvature: spread,
        parallelism,
        center_distance,
        level,
        force_closure: true,
        opening: match cfg.approach_clearance {
            Some(c) => (width + 2.0 * c).min(ctx.gripper.max_opening),
            None => ctx.gripper.max_opening,
        },
    })
}

/// Distance from `c` to the line through `p` along unit `d`, px.
pub(crate) fn closing_line_distance(c: (f64, f64), p: (i32, i32), d: (f64, f64)) -> f64 {
    ((c.0 - f64::from(p.0)) * d.1 - (c.1 - f64::from(p.1)) * d.0).abs()
}

/// True when every pixel strictly between p1 and p2 on their 8-connected
/// digital segment ([`Ray::segment`]) is part.
fn segment_inside(raster: &crate::raster::Raster<'_>, p1: (i32, i32), p2: (i32, i32)) -> bool {
    let (ray, steps) = Ray::segment(p1, p2);
    ray.first_background(raster, steps - 1).is_none()
}

pub(crate) fn to_f64(p: (i32, i32)) -> (f64, f64) {
    (f64::from(p.0), f64::from(p.1))
}

/// Angle between two axial directions (mod π), in `[0, π/2]`.
#[cfg(test)]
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
