//! `vgr`: vision-guided robotic pick-and-sort.
//!
//! Find a part in a camera image, drive a 4-DOF arm onto it with a hybrid of
//! computed kinematics and visual servoing, plan a two-finger grasp straight
//! from the image, and sort the part. This facade re-exports the member
//! crates under short names, with `image` and `nalgebra` (their types are in
//! the public API), and holds the thesis' scenarios on the simulated cell.
//!
//! | module | crate | for |
//! |---|---|---|
//! | [`vision`] | `vgr-vision` | pixels → parts: thresholds, labelling, features, boundary image, real scenes |
//! | [`grasp`] | `vgr-grasp` | boundary image → two-finger grasp (quadtree planner) |
//! | [`kinematics`] | `vgr-kinematics` | poses, cameras, interaction matrix, calibrations |
//! | [`nn`] | `vgr-nn` | the small backprop network |
//! | [`servo`] | `vgr-servo` | PD law, gains, hybrid positioner (pure) |
//! | [`hal`] | `vgr-hal` | the Camera, Arm and Gripper traits |
//! | [`drivers`] | `vgr-drivers` | LineArm, serial transport, image-sequence camera |
//! | [`cell`] | `vgr-cell` | calibration, positioning, the sorting cell, records, observers |
//! | [`sim`] | `vgr-sim` | the simulated cell (feature `sim`, on by default) |
//! | [`types`] | `vgr-types` | the shared value types |

pub use image;
pub use nalgebra;
pub use vgr_cell as cell;
pub use vgr_drivers as drivers;
pub use vgr_grasp as grasp;
pub use vgr_hal as hal;
pub use vgr_kinematics as kinematics;
pub use vgr_nn as nn;
pub use vgr_servo as servo;
#[cfg(feature = "sim")]
pub use vgr_sim as sim;
pub use vgr_types as types;
pub use vgr_vision as vision;

#[cfg(feature = "sim")]
pub mod campaign;
#[cfg(feature = "sim")]
pub mod scenarios;
#[cfg(feature = "sim")]
pub mod trays;

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
