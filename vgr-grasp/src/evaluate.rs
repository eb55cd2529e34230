//! Node evaluation (§5.4): the features of one candidate contact in the
//! pseudocode's order, each able to reject it, and the fixed context of a plan
//! they read.

use std::f64::consts::{FRAC_PI_2, PI};

use vgr_vision::BoundaryImage;

use crate::config::PlannerConfig;
use crate::error::GraspError;
use crate::gripper::Gripper;
use crate::opposite::{Opposite, find_opposite, inward_normal, snap_to_boundary};
use crate::quadtree::{BoundarySet, Window};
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

pub(crate) type Dropped = (Rejection, Option<(i32, i32)>);

/// The features of a candidate in the pseudocode's order, each able to
/// reject it: the grasp it would be, or why not (with the opposite contact
/// when the search got that far).
pub(crate) fn features(
    ctx: &Context<'_>,
    p1: (i32, i32),
    w: &Window,
    level: u8,
) -> Result<Grasp, Dropped> {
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

pub(crate) fn to_f64(p: (i32, i32)) -> (f64, f64) {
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
