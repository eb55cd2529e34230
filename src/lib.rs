//! `vgr`: vision-guided robotic pick-and-sort.
//!
//! Find a part in a camera image, drive a 4-DOF arm onto it with a hybrid of
//! computed kinematics and visual servoing, plan a two-finger grasp straight
//! from the image, and sort the part. This facade re-exports the member
//! crates and holds the cell loop that talks to hardware through `vgr-hal`.

pub use vgr_grasp as grasp;
pub use vgr_hal as hal;
pub use vgr_kinematics as kinematics;
pub use vgr_nn as nn;
pub use vgr_servo as servo;
#[cfg(feature = "sim")]
pub use vgr_sim as sim;
pub use vgr_vision as vision;

pub mod cell;
mod error;
pub mod positioning;

pub use error::{Device, Error};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
