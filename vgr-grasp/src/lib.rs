//! Image-based two-finger grasp planning (thesis §5): a quadtree sampler over
//! a [`vgr_vision::BoundaryImage`], the fitness of Eq. 29, the opposite-contact
//! search along the surface normal, and a gripper collision window — with no
//! model of the part and no curve fitting.
//!
//! Entry points: [`plan_grasp`] (the quadtree planner with early stop) and
//! [`plan_exhaustive`] (the same evaluation on every boundary pixel: the
//! quality reference). Both take a [`Gripper`] measured in image pixels and a
//! [`PlannerConfig`], and return a [`PlanReport`].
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
//!    reject: curvature (circular standard deviation of the doubled normal
//!    angles in the window, so 0 and π agree), opposite contact, width,
//!    parallelism and centre distance, cost; the collision check runs last,
//!    only on candidates that would become the best or a ranked retry.
//! 3. Opposite contact (§5.4.1.1): binary search along the inward normal for
//!    an inside→outside transition, then a check that the line does not leave
//!    the part before it (Fig. 15), continuing from the first gap: the result
//!    is exactly the first exit a pixel-by-pixel walk finds.
//! 4. Early stop (§5.2) after the first level with an acceptable grasp.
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
//! - the contact normal is the axial mean of the 3×3 boundary neighbourhood;
//! - the exhaustive reference takes each pixel's curvature from its
//!   `max_level` window.
//!
//! Pure: no files, clocks, threads or printing.

mod audit;
pub mod benchmark;
mod collision;
mod config;
mod error;
mod evaluate;
mod gripper;
mod opposite;
mod planner;
mod quadtree;
mod raster;
mod report;

pub use audit::{AuditCheck, CheckKind, GraspAudit, verify_grasp};
pub use config::{MAX_LEVEL, PlannerConfig};
pub use error::GraspError;
pub use gripper::{Gripper, MAX_GRIPPER_PX};
pub use planner::{plan_exhaustive, plan_grasp};
pub use report::{Grasp, LevelStats, PlanReport, Rejection, Rejections, Sample};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
