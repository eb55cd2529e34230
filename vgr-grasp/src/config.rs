//! Planner parameters: the fitness weights of Eq. 29 and their scales, the
//! acceptance threshold, the quadtree depth and the collision tolerance.

use crate::error::{GraspError, check_min, config_error};

/// Most retries [`crate::PlanReport::ranked`] may keep
/// ([`PlannerConfig::max_ranked`]): each insertion scans the list.
pub const MAX_RANKED: usize = 256;

/// Most candidates one [`crate::plan_grasp`] evaluates, over all its levels
/// and the refinement: a bound on its work whatever the configuration. The
/// thesis' five levels sample at most 10 912 (Table 6), so only deeper
/// levels on large parts reach it; the plan then stops and says so in
/// [`crate::PlanReport::work_limited`]. At a few microseconds a candidate
/// this keeps any plan on a 640 × 480 image within tens of milliseconds.
pub const MAX_CANDIDATES: usize = 32_768;

/// Most collision checks one [`crate::plan_grasp`] runs (each samples the
/// fingers' swept footprints, clipped to the part's box).
pub const MAX_COLLISION_CHECKS: usize = 2_048;

/// Deepest quadtree level accepted (level 5 is the deepest of Table 6; a
/// level-`L` grid has `2^(L+1)` windows a side, so level 8 is 512×512).
pub const MAX_LEVEL: u8 = 8;

/// Planner parameters. [`PlannerConfig::default`] holds the documented
/// defaults; [`PlannerConfig::validate`] checks a hand-built one.
///
/// The cost of a grasp (Eq. 29) is
/// `a·σ/max_curvature + b·Δ/atan(μ) + c·d/R`, where σ is the circular standard
/// deviation of the boundary normals in the contact's window (rad), Δ the angle
/// between the two contact normals (rad, in `[0, π/2]`), `d` the distance from
/// the centroid to the grasp line and `R` half the diagonal of the part's
/// bounding box. Each feature is scaled so that 1 is its marginal value: the
/// largest curvature the planner accepts at all, the friction-cone half-angle,
/// and a line through the edge of the part.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct PlannerConfig {
    /// Weight `a` of the curvature (default 1.0: the most important feature).
    pub curvature_weight: f64,
    /// Weight `b` of the parallelism (default 0.6).
    pub parallelism_weight: f64,
    /// Weight `c` of the centre distance (default 0.3: the least important).
    pub center_weight: f64,
    /// A grasp is acceptable at or below this cost (default 0.7, §5.4.1).
    pub accept_cost: f64,
    /// Deepest quadtree level, `1..=MAX_LEVEL` (default 5).
    pub max_level: u8,
    /// Stop after the first level whose best grasp is acceptable (default
    /// true). Off, every level up to `max_level` is evaluated.
    pub early_stop: bool,
    /// After the levels, refine (default true): the best grasp over every
    /// boundary pixel, by branch and bound from the levels' result (a
    /// candidate is dropped as soon as its line's centre distance alone
    /// makes it costlier than what it would have to beat), so the grasp is
    /// the exhaustive plan's at a fraction of its time. Off, the plan is the
    /// thesis' quadtree alone.
    pub refine: bool,
    /// A window is kept if at least this fraction of its pixels are boundary
    /// (default 0.0: any boundary pixel keeps it, so no boundary is lost). The
    /// thesis' 5 % rule drops every window wider than about 20 px that a thin
    /// boundary crosses, so it is available but not the default.
    pub min_occupancy: f64,
    /// Windows whose normals spread more than this (circular standard
    /// deviation, rad) are rejected before any other work (default 0.25 rad,
    /// about 14°); it is also the curvature scale of the cost.
    pub max_curvature: f64,
    /// Coulomb friction coefficient μ between finger pad and part (default 0.5);
    /// `atan μ` is the friction-cone half-angle used to scale parallelism and to
    /// decide force closure.
    pub friction: f64,
    /// Part pixels allowed under both finger footprints together before the
    /// grasp counts as a collision (default 4: quantised angles leave slivers).
    pub collision_tolerance: u32,
    /// How far past each contact the jaws open before they close, px:
    /// `None` (default) opens them fully, to `max_opening` (the thesis'
    /// gripper and the simulator's); `Some(c)` opens them to
    /// `min(width + 2c, max_opening)` for a gripper that pre-shapes its
    /// opening, so the fingers land nearer the part and sweep less
    /// ([`crate::Grasp::opening`]).
    pub approach_clearance: Option<f64>,
    /// How many acceptable, collision-free grasps [`crate::PlanReport::ranked`]
    /// keeps for retries (default 8; `1..=MAX_RANKED`).
    pub max_ranked: usize,
    /// Record every evaluated candidate in [`crate::PlanReport::samples`]
    /// (default true; turn off to save the allocation).
    pub record_samples: bool,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            curvature_weight: 1.0,
            parallelism_weight: 0.6,
            center_weight: 0.3,
            accept_cost: 0.7,
            max_level: 5,
            early_stop: true,
            refine: false,
            min_occupancy: 0.0,
            max_curvature: 0.25,
            friction: 0.5,
            collision_tolerance: 4,
            approach_clearance: None,
            max_ranked: 8,
            record_samples: true,
        }
    }
}

impl PlannerConfig {
    /// Checks every field: weights finite and non-negative, `accept_cost`,
    /// `max_curvature` and `friction` finite and positive, `max_level` in
    /// `1..=MAX_LEVEL`, `min_occupancy` in `[0, 1)`, `max_ranked >= 1`.
    pub fn validate(&self) -> Result<(), GraspError> {
        check_min(self.curvature_weight, 0.0, "curvature_weight", config_error)?;
        check_min(
            self.parallelism_weight,
            0.0,
            "parallelism_weight",
            config_error,
        )?;
        check_min(self.center_weight, 0.0, "center_weight", config_error)?;
        positive(self.accept_cost, "accept_cost")?;
        positive(self.max_curvature, "max_curvature")?;
        positive(self.friction, "friction")?;
        check_min(self.min_occupancy, 0.0, "min_occupancy", config_error)?;
        if self.min_occupancy >= 1.0 {
            return Err(config_error(
                "min_occupancy",
                format!("{} is not below 1", self.min_occupancy),
            ));
        }
        if !(1..=MAX_LEVEL).contains(&self.max_level) {
            return Err(config_error(
                "max_level",
                format!("{} is not in 1..={MAX_LEVEL}", self.max_level),
            ));
        }
        if let Some(c) = self.approach_clearance {
            check_min(c, 0.0, "approach_clearance", config_error)?;
        }
        if !(1..=MAX_RANKED).contains(&self.max_ranked) {
            return Err(config_error(
                "max_ranked",
                format!("{} is not in 1..={MAX_RANKED}", self.max_ranked),
            ));
        }
        Ok(())
    }

    /// Friction-cone half-angle `atan μ`, rad.
    pub fn friction_angle(&self) -> f64 {
        self.friction.atan()
    }
}

fn positive(value: f64, field: &'static str) -> Result<(), GraspError> {
    check_min(value, 0.0, field, config_error)?;
    if value == 0.0 {
        return Err(config_error(field, "must be positive".into()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_orders_weights_like_the_thesis() {
        let c = PlannerConfig::default();
        assert!(c.validate().is_ok());
        assert!(c.curvature_weight > c.parallelism_weight);
        assert!(c.parallelism_weight > c.center_weight);
        assert_eq!(c.accept_cost, 0.7);
    }

    #[test]
    fn rejects_each_bad_field_by_name() {
        let good = PlannerConfig::default();
        let cases = [
            (
                PlannerConfig {
                    curvature_weight: f64::NAN,
                    ..good
                },
                "curvature_weight",
            ),
            (
                PlannerConfig {
                    parallelism_weight: -0.1,
                    ..good
                },
                "parallelism_weight",
            ),
            (
                PlannerConfig {
                    center_weight: f64::NEG_INFINITY,
                    ..good
                },
                "center_weight",
            ),
            (
                PlannerConfig {
                    accept_cost: 0.0,
                    ..good
                },
                "accept_cost",
            ),
            (
                PlannerConfig {
                    max_curvature: -1.0,
                    ..good
                },
                "max_curvature",
            ),
            (
                PlannerConfig {
                    friction: f64::NAN,
                    ..good
                },
                "friction",
            ),
            (
                PlannerConfig {
                    min_occupancy: 1.0,
                    ..good
                },
                "min_occupancy",
            ),
            (
                PlannerConfig {
                    max_level: 0,
                    ..good
                },
                "max_level",
            ),
            (
                PlannerConfig {
                    max_level: MAX_LEVEL + 1,
                    ..good
                },
                "max_level",
            ),
            (
                PlannerConfig {
                    max_ranked: 0,
                    ..good
                },
                "max_ranked",
            ),
        ];
        for (c, name) in cases {
            match c.validate() {
                Err(GraspError::InvalidConfig { field, .. }) => assert_eq!(field, name, "{c:?}"),
                other => panic!("{c:?} gave {other:?}"),
            }
        }
    }
}
