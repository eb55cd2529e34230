//! Image-based two-finger grasp planning (thesis §5): a quadtree sampler over
//! a [`vgr_vision::BoundaryImage`], the fitness of Eq. 29, the opposite-contact
//! search along the surface normal, and a gripper collision window — with no
//! model of the part and no curve fitting.
//!
//! Entry points: [`plan_grasp`] (the quadtree planner with early stop, and an
//! optional branch-and-bound refinement) and [`plan_exhaustive`] (the same
//! evaluation on every boundary pixel: the quality reference). Both take a
//! [`Gripper`] measured in image pixels (or [`Gripper::from_mm`]) and a
//! [`PlannerConfig`], and return a [`PlanReport`]. [`verify_grasp`] audits
//! any grasp against the part's mask with geometry of its own, and
//! [`benchmark`] scores grasps as the grasp-detection literature does.
//!
//! # Conventions
//!
//! - Image coordinates: u right, v down, px, pixel centres at integer
//!   coordinates (as `vgr_vision` centroids). Angles in radians.
//! - [`Grasp::p1`] is the sampled contact, [`Grasp::p2`] the one found
//!   opposite it; [`Grasp::width`] is the distance between the two contact
//!   pixel centres; [`Grasp::angle`] is the direction p1→p2,
//!   `atan2(v2 − v1, u2 − u1)`, folded modulo π into `[−π/2, π/2)` (from +u
//!   toward +v like `vgr_vision::Blob::orientation`; the kinematics' image
//!   angle is its negative, `vgr_kinematics::ImageState::theta_from_pixel_angle`);
//!   the tool goes to [`Grasp::center`].
//! - The gripper opens fully (`max_opening`) before it descends; each finger
//!   is a `finger_width × finger_depth` rectangle aligned with the grasp axis.
//!   A grasp collides when more than `collision_tolerance` part pixels lie
//!   under the two fingers at the open jaw or in the bands they sweep while
//!   closing onto their contacts. Off the image counts as free space (a part
//!   clipped by the frame edge is for the vision step to refuse).
//! - [`PlanReport::ranked`] lists the acceptable grasps best first: when the
//!   first fails on the robot, retry with the next.
//!
//! # Algorithm (and what the thesis leaves open)
//!
//! 1. Quadtree (§5.3) rooted at the part's bounding box; level `L` is a
//!    `2^(L+1)`-a-side grid, windows without boundary are dropped (never a
//!    window with boundary, so no boundary pixel is lost), and each kept
//!    window samples the boundary pixel nearest its centre on its vertical and
//!    on its horizontal midline: at most 32, 128, 512, 2048, 8192 points at
//!    levels 1..5 (Table 6).
//! 2. Node evaluation (§5.4) in the pseudocode's order, each step able to
//!    reject: the window's curvature (circular standard deviation of the
//!    doubled normal angles in it, so 0 and π agree), opposite contact,
//!    width, the segment between the final contacts inside the part, each
//!    contact's normal cone (the normals within 4 px: a spread beyond
//!    `max_curvature` is a vertex, refused; the line must lie in every
//!    normal's friction cone), parallelism and centre distance, cost; the
//!    collision check runs last, only on candidates that would become the
//!    best or a ranked retry.
//! 3. Opposite contact (§5.4.1.1): binary search along the inward normal for
//!    an inside→outside transition, then a check that the line does not leave
//!    the part before it (Fig. 15), continuing from the first gap: the result
//!    is exactly the first exit a pixel-by-pixel walk finds.
//! 4. Early stop (§5.2) after the first level with an acceptable grasp.
//! 5. Optionally ([`PlannerConfig::refine`]) a branch and bound over every
//!    boundary pixel against the best cost found, which ends at the
//!    exhaustive plan's best grasp.
//!
//! Work is bounded whatever the configuration: at most [`MAX_CANDIDATES`]
//! candidates and [`MAX_COLLISION_CHECKS`] collision checks per plan (each
//! clipped to the part's box), [`MAX_RANKED`] retries, so no plan on a
//! 640 × 480 image takes more than a few tens of milliseconds (measured: a
//! 460 px disc with 16 384 px fingers at level 8, 40 ms; salt-and-pepper
//! noise with every threshold at 10³⁰⁰, 47 ms, reported `work_limited`).
//!
//! Where the thesis is open or garbled, this crate decided:
//! - the cost's scales (Eq. 29 gives only "a cost of 1 is marginal"):
//!   curvature over `max_curvature`, parallelism over the friction-cone
//!   half-angle `atan μ`, centre distance over half the part's bounding-box
//!   diagonal; weights 1.0 > 0.6 > 0.3 in the thesis' order of importance;
//! - the "5 % occupancy" window rule is off by default (`min_occupancy` 0):
//!   with a one-pixel boundary it would drop most coarse windows;
//! - one sample per midline (the crossing nearest the window centre), so a
//!   level never exceeds Table 6's counts;
//! - the contact normal is the axial mean of the 3×3 boundary neighbourhood
//!   (for the search direction and the parallelism);
//! - the cost's curvature is the thesis' window spread, so the same contact
//!   costs differently at each level; the exhaustive reference therefore
//!   takes each pixel's least-spread window over levels `1..=max_level`
//!   (derived: with every other feature independent of the level that is
//!   the pixel's best cost, so no sampled plan can beat it — the old
//!   reference took the finest window only and was beaten on 1–9 shapes per
//!   data set). A contact-local spread instead lost 9 points of top-1 on the
//!   Cornell scenes: the window's scale rewards the long straight contact
//!   regions people grasp;
//! - the centre distance is measured to the closing line (p1's inward
//!   normal, which the contacts lie on up to a pixel), so it is known before
//!   the opposite search and bounds the refinement;
//! - a grasp must be force closure under the normal cones (the thesis only
//!   reports it): a grasp whose fingers would slide is not returned.
//!
//! Pure: no files, clocks, threads or printing.

mod audit;
pub mod benchmark;
mod collision;
mod config;
mod error;
mod evaluate;
mod gripper;
mod obstacles;
mod opposite;
mod planner;
mod quadtree;
mod raster;
mod report;

pub use audit::{AuditCheck, CheckKind, GraspAudit, verify_grasp};
pub use config::{MAX_CANDIDATES, MAX_COLLISION_CHECKS, MAX_LEVEL, MAX_RANKED, PlannerConfig};
pub use error::GraspError;
pub use gripper::{Gripper, MAX_GRIPPER_PX};
pub use obstacles::{MAX_CLEARANCE_PX, Obstacles};
pub use planner::{plan_exhaustive, plan_grasp, plan_grasp_among};
pub use report::{Grasp, LevelStats, PlanReport, Rejection, Rejections, Sample};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
