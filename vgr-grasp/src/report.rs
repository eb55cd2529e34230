//! What a plan returns: the grasp, per-level statistics and the samples.

/// A two-finger grasp in image coordinates (u right, v down, px; pixel
/// centres at integer coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Grasp {
    /// The sampled contact (a boundary pixel), (u, v).
    pub p1: (f64, f64),
    /// The opposite contact found along p1's inward normal, (u, v).
    pub p2: (f64, f64),
    /// Midpoint of the contacts: where the tool centre goes, (u, v).
    pub center: (f64, f64),
    /// Orientation of the grasp line, rad: the direction p1→p2,
    /// `atan2(v2 − v1, u2 − u1)`, folded modulo π into `[−π/2, π/2)` (the jaw
    /// is symmetric, so angle and angle + π close on the same contacts). 0:
    /// the jaw closes along the image u axis; positive turns toward +v (down),
    /// i.e. clockwise as the image is displayed.
    pub angle: f64,
    /// Distance between the contact pixel centres, px: the part width the
    /// jaw closes on.
    pub width: f64,
    /// Cost of Eq. 29 (lower is better; acceptable at or below
    /// `PlannerConfig::accept_cost`).
    pub cost: f64,
    /// Circular standard deviation of the normals in the quadtree window
    /// that sampled p1 at `level`, rad: the cost's curvature term (for
    /// `plan_exhaustive` and the refinement, the least-spread window holding
    /// p1 over the levels, and `level` is that window's).
    pub curvature: f64,
    /// Angle between the two contact normals, rad, in `[0, π/2]`.
    pub parallelism: f64,
    /// Perpendicular distance from the centroid to the closing line (p1's
    /// inward normal, along which p2 was found: the contacts lie on it up to
    /// a pixel's rounding), px.
    pub center_distance: f64,
    /// Quadtree level that sampled p1 (for `plan_exhaustive`: `max_level`,
    /// whose windows give the curvature).
    pub level: u8,
    /// Nguyen's force closure for friction μ: the grasp line lies inside both
    /// contacts' friction cones (every normal within 4 px of each contact
    /// within `atan μ` of the line). Always true for a planned grasp — the
    /// planner refuses the others — and kept for grasps made elsewhere.
    pub force_closure: bool,
    /// The jaw opening at the approach, px: the gripper's `max_opening`, or
    /// less with `PlannerConfig::approach_clearance`. The fingers descend
    /// this far apart, and the collision check and
    /// [`Grasp::finger_footprints`] place them there.
    #[cfg_attr(feature = "serde", serde(default))]
    pub opening: f64,
}

impl Grasp {
    /// The two fingers' footprints at the open jaw, as the collision check
    /// places them: for each finger (first on p1's side) the corners of its
    /// `finger_width × finger_depth` rectangle, from `max_opening/2` to
    /// `max_opening/2 + finger_depth` from the centre along the grasp axis, in
    /// (u, v) px. For drawing, or for a simulator's gripper geometry.
    ///
    /// ```
    /// use vgr_grasp::{Grasp, Gripper};
    /// let g = Grasp {
    ///     p1: (10.0, 50.0), p2: (30.0, 50.0), center: (20.0, 50.0), angle: 0.0,
    ///     width: 20.0, cost: 0.0, curvature: 0.0, parallelism: 0.0,
    ///     center_distance: 0.0, level: 1, force_closure: true, opening: 40.0,
    /// };
    /// let [left, right] = g.finger_footprints(&Gripper::new(2.0, 40.0, 6.0, 5.0));
    /// assert_eq!(left[0], (-5.0, 47.0));
    /// assert_eq!(right[2], (45.0, 53.0));
    /// ```
    pub fn finger_footprints(&self, gripper: &crate::Gripper) -> [[(f64, f64); 4]; 2] {
        let (mut ux, mut uy) = (self.p2.0 - self.p1.0, self.p2.1 - self.p1.1);
        let len = (ux * ux + uy * uy).sqrt();
        if len > 0.0 {
            (ux, uy) = (ux / len, uy / len);
        } else {
            (ux, uy) = (self.angle.cos(), self.angle.sin());
        }
        // A grasp made without an opening (0) opens the gripper fully.
        let opening = if self.opening > 0.0 {
            self.opening
        } else {
            gripper.max_opening
        };
        let (s0, s1) = (opening / 2.0, opening / 2.0 + gripper.finger_depth);
        let t = gripper.finger_width / 2.0;
        let at = |s: f64, t: f64| {
            (
                self.center.0 + s * ux - t * uy,
                self.center.1 + s * uy + t * ux,
            )
        };
        [
            [at(-s1, -t), at(-s0, -t), at(-s0, t), at(-s1, t)],
            [at(s0, -t), at(s1, -t), at(s1, t), at(s0, t)],
        ]
    }
}

/// Why a candidate was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Rejection {
    /// Its quadtree window's normals, or the normals around either contact,
    /// spread more than `max_curvature` (a contact on a vertex).
    Curvature,
    /// No valid opposite contact: the inward side is ambiguous, the line's
    /// first exit is not on the boundary, or the segment between the final
    /// contacts leaves the part.
    NoOpposite,
    /// The grasp line leaves the friction cone of a normal around either
    /// contact: the fingers would slide.
    NoForceClosure,
    /// The part is wider than the gripper's `max_opening` there.
    TooWide,
    /// The part is narrower than the gripper's `min_opening` there.
    TooNarrow,
    /// A finger's footprint (open, or closing) covers part pixels beyond the
    /// collision tolerance.
    Collision,
    /// A finger's footprint (open, or closing), or the gripper body's when
    /// the obstacles carry it, touches a neighbour: an occupied pixel of
    /// the plan's [`Obstacles`](crate::Obstacles).
    Neighbour,
    /// It passed every check but costs more than `accept_cost` (its
    /// collision is checked only if it would be the best, see
    /// [`PlanReport::best`]).
    AboveAcceptCost,
}

/// Rejection counts by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rejections {
    /// Curvature too high.
    pub curvature: usize,
    /// No valid opposite point.
    pub no_opposite: usize,
    /// Not force closure.
    pub no_force_closure: usize,
    /// Wider than the gripper.
    pub too_wide: usize,
    /// Narrower than the gripper's minimum.
    pub too_narrow: usize,
    /// Collision.
    pub collision: usize,
    /// A finger would touch a neighbour.
    pub neighbour: usize,
    /// Costlier than `accept_cost`.
    pub above_accept_cost: usize,
}

impl Rejections {
    /// Counts one rejection.
    pub fn add(&mut self, why: Rejection) {
        match why {
            Rejection::Curvature => self.curvature = self.curvature.saturating_add(1),
            Rejection::NoOpposite => self.no_opposite = self.no_opposite.saturating_add(1),
            Rejection::NoForceClosure => {
                self.no_force_closure = self.no_force_closure.saturating_add(1);
            }
            Rejection::TooWide => self.too_wide = self.too_wide.saturating_add(1),
            Rejection::TooNarrow => self.too_narrow = self.too_narrow.saturating_add(1),
            Rejection::Collision => self.collision = self.collision.saturating_add(1),
            Rejection::Neighbour => self.neighbour = self.neighbour.saturating_add(1),
            Rejection::AboveAcceptCost => {
                self.above_accept_cost = self.above_accept_cost.saturating_add(1);
            }
        }
    }

    /// Adds another set of counts.
    pub fn merge(&mut self, other: &Rejections) {
        self.curvature = self.curvature.saturating_add(other.curvature);
        self.no_opposite = self.no_opposite.saturating_add(other.no_opposite);
        self.no_force_closure = self.no_force_closure.saturating_add(other.no_force_closure);
        self.too_wide = self.too_wide.saturating_add(other.too_wide);
        self.too_narrow = self.too_narrow.saturating_add(other.too_narrow);
        self.collision = self.collision.saturating_add(other.collision);
        self.neighbour = self.neighbour.saturating_add(other.neighbour);
        self.above_accept_cost = self
            .above_accept_cost
            .saturating_add(other.above_accept_cost);
    }

    /// Width rejections, either way.
    pub fn width(&self) -> usize {
        self.too_wide.saturating_add(self.too_narrow)
    }

    /// All rejections.
    pub fn total(&self) -> usize {
        [
            self.no_opposite,
            self.no_force_closure,
            self.width(),
            self.collision,
            self.neighbour,
            self.above_accept_cost,
        ]
        .into_iter()
        .fold(self.curvature, usize::saturating_add)
    }

    /// The most frequent reason (ties go to the earlier reason in
    /// [`Rejection`] order); `None` when nothing was rejected.
    pub fn dominant(&self) -> Option<Rejection> {
        let counts = [
            (Rejection::Curvature, self.curvature),
            (Rejection::NoOpposite, self.no_opposite),
            (Rejection::NoForceClosure, self.no_force_closure),
            (Rejection::TooWide, self.too_wide),
            (Rejection::TooNarrow, self.too_narrow),
            (Rejection::Collision, self.collision),
            (Rejection::Neighbour, self.neighbour),
            (Rejection::AboveAcceptCost, self.above_accept_cost),
        ];
        counts
            .iter()
            .filter(|(_, n)| *n > 0)
            .fold(
                None,
                |best: Option<(Rejection, usize)>, &(r, n)| match best {
                    Some((_, bn)) if bn >= n => best,
                    _ => Some((r, n)),
                },
            )
            .map(|(r, _)| r)
    }
}

/// Statistics of one quadtree level.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LevelStats {
    /// Level, 1-based (level `L` is a `2^(L+1)`-a-side grid over the part);
    /// 0 for the refinement pass (`PlannerConfig::refine`).
    pub level: u8,
    /// Windows examined: the children of the windows kept one level up.
    pub windows: usize,
    /// Windows that hold boundary and were kept.
    pub boundary_windows: usize,
    /// Candidate contacts sampled (midline crossings), the "Number of
    /// Points" of Table 6 (at most `2·4^(L+1)`).
    pub candidates: usize,
    /// Candidates dropped, by reason.
    pub rejections: Rejections,
    /// Lowest cost of a collision-free grasp found up to and including this
    /// level (acceptable or not); `None` before any.
    pub best_cost: Option<f64>,
    /// Collision checks run (each samples the fingers' swept footprints).
    #[cfg_attr(feature = "serde", serde(default))]
    pub collision_checks: usize,
}

/// One evaluated candidate, for drawing (the left panels of Figs. 34–39).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sample {
    /// The sampled contact, (u, v) px.
    pub p1: (f64, f64),
    /// The opposite contact, when the search got that far.
    pub p2: Option<(f64, f64)>,
    /// Level that sampled it.
    pub level: u8,
    /// Cost, when all features were computed.
    pub cost: Option<f64>,
    /// Why it was dropped; `None` if it passed every check it was given (the
    /// collision check is only run on candidates that could enter the result).
    pub rejection: Option<Rejection>,
}

/// The result of a plan.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlanReport {
    /// The best acceptable grasp (cost at most `accept_cost`, collision
    /// free), or `None` with the reasons in `levels`.
    pub grasp: Option<Grasp>,
    /// Acceptable, collision-free grasps, best first, at most
    /// `PlannerConfig::max_ranked`, with near-duplicates (both contacts within
    /// 2 px of a better one's) left out: the next entries are the retries when
    /// the first grasp fails. `ranked[0]` is `grasp`. With early stop only the
    /// levels evaluated contribute (often one or two entries); plan with
    /// `early_stop: false` when more alternatives are wanted.
    pub ranked: Vec<Grasp>,
    /// The lowest-cost collision-free grasp even if it is not acceptable (for
    /// diagnosis); equals `grasp` when that is `Some`.
    pub best: Option<Grasp>,
    /// Per-level statistics, in order, up to the level where the plan stopped.
    pub levels: Vec<LevelStats>,
    /// Every evaluated candidate (empty when `record_samples` is off).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub samples: Vec<Sample>,
    /// The plan reached a work cap ([`crate::MAX_CANDIDATES`] evaluated
    /// candidates or [`crate::MAX_COLLISION_CHECKS`] collision checks) and
    /// stopped early: the result is the best of what it evaluated.
    #[cfg_attr(feature = "serde", serde(default))]
    pub work_limited: bool,
}

impl PlanReport {
    /// Rejection counts summed over all levels.
    pub fn rejections(&self) -> Rejections {
        let mut total = Rejections::default();
        for l in &self.levels {
            total.merge(&l.rejections);
        }
        total
    }

    /// Candidates sampled over all levels.
    pub fn candidates(&self) -> usize {
        self.levels
            .iter()
            .fold(0, |n, l| n.saturating_add(l.candidates))
    }

    /// The deepest level evaluated.
    pub fn final_level(&self) -> u8 {
        self.levels.last().map_or(0, |l| l.level)
    }

    /// The `n`-th best acceptable grasp (0 is [`PlanReport::grasp`]).
    pub fn nth_best(&self, n: usize) -> Option<&Grasp> {
        self.ranked.get(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominant_reason_is_the_most_frequent_with_ties_to_the_earlier() {
        let mut r = Rejections::default();
        assert_eq!(r.dominant(), None);
        for why in [
            Rejection::Collision,
            Rejection::TooWide,
            Rejection::Collision,
        ] {
            r.add(why);
        }
        assert_eq!(r.dominant(), Some(Rejection::Collision));
        r.add(Rejection::TooWide);
        // 2 and 2: TooWide comes first in the enum.
        assert_eq!(r.dominant(), Some(Rejection::TooWide));
        assert_eq!((r.width(), r.total()), (2, 4));
        let mut sum = Rejections::default();
        sum.merge(&r);
        sum.merge(&r);
        assert_eq!(sum.collision, 4);
    }
}
