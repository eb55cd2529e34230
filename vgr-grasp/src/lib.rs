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
//! Conventions: image coordinates, u right and v down, pixel centres at
//! integer coordinates; angles in radians. See [`Grasp::angle`].
//!
//! Pure: no files, clocks, threads or printing.

mod collision;
mod config;
mod error;
mod gripper;
mod opposite;
mod planner;
mod quadtree;
mod raster;
mod report;

pub use config::{MAX_LEVEL, PlannerConfig};
pub use error::GraspError;
pub use gripper::{Gripper, MAX_GRIPPER_PX};
pub use planner::{plan_exhaustive, plan_grasp};
pub use report::{Grasp, LevelStats, PlanReport, Rejection, Rejections, Sample};
