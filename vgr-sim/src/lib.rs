//! A simulated vision-guided robot cell implementing the `vgr-hal` traits:
//! an eye-in-hand camera, a side camera, a 4-DOF arm, a parallel-jaw gripper,
//! a table scene and the thesis' parts library. Every vgr test and example
//! runs on it.
//!
//! # Building a cell
//!
//! [`SimCell::new`] takes a [`SimConfig`] (every parameter with a documented
//! default; [`SimConfig::ideal`] removes noise, perturbations and arm error
//! for tests) and a seed. [`SimCell::eye_camera`], [`SimCell::side_camera`],
//! [`SimCell::arm`] and [`SimCell::gripper`] hand out devices implementing
//! [`vgr_hal::Camera`], [`vgr_hal::Arm`] and [`vgr_hal::Gripper`]; they share
//! one world behind an `Arc<Mutex<_>>`, so a cell loop holds all four at
//! once and each can be borrowed `&mut` independently.
//!
//! # Frames and units
//!
//! Those of `vgr-kinematics`: world mm, z up, table top at z = 0, a
//! [`vgr_kinematics::WorldPose`] is the tool point (centre between the
//! fingertips) and θ about world z; the grasp axis is the tool's x axis.
//!
//! # The scene
//!
//! A part ([`Part`]) is an extruded outline ([`Outline`]: a polygon with
//! holes, curves as dense polygons) with a height, a gray level and a
//! ground-truth [`PartClass`]; its pose ([`PartPose`]) is that of its area
//! centroid. [`LibraryPart`] builds the thesis' targets. Bins are openings
//! in the table: a part released over one falls in and leaves the scene.
//!
//! # What the devices do
//!
//! * **Eye-in-hand camera**: the kinematics crate's pinhole model with the
//!   cell's TRUE (perturbed) parameters, rendering at the arm's true pose:
//!   the table with a world-fixed lighting gradient, each part as the prism
//!   it is (walls in a darker shade, top face in its gray), area-coverage
//!   anti-aliasing, seeded sensor noise.
//! * **Side camera**: the kinematics crate's `SideCamera`, bright gripper
//!   (fingers plus a body that leaves the image at the top) and bright part
//!   silhouettes on a dark background; the table top is dark too.
//! * **Arm**: workspace limits ([`SimError::OutOfWorkspace`], no motion),
//!   systematic scale and offset error plus seeded noise in where it really
//!   goes; `pose()` reports the encoder (commanded) pose.
//! * **Gripper**: outcome from geometry and friction (see [`grasp`]).
//! * **Clock**: simulated; each move, frame and gripper action advances it
//!   ([`SimCell::time`], frame timestamps).
//!
//! # Faults
//!
//! [`Faults`] (in [`SimConfig::faults`] or [`SimCell::set_faults`]):
//! dropped frames (`capture` → [`SimError::Timeout`]), noise bursts, a part
//! that vanishes, an occluder in the eye view, an arm fault at a chosen move
//! ([`SimError::Fault`]), the part nudged during the approach.
//!
//! # Determinism
//!
//! Each random process has its own ChaCha stream derived from the seed (arm
//! noise, each camera's noise, each camera's fault draws), so the same seed
//! and the same sequence of calls give the same frames bit for bit, and
//! capturing from one camera never changes what the other one sees.
//!
//! # What is approximated
//!
//! * Parts are vertical prisms with a uniform gray top; real cups taper and
//!   have rims. Walls take one shade (`wall_shade` × the part's gray).
//! * Lighting is a world-fixed linear gradient evaluated on the table plane
//!   under each pixel and applied to parts too (their tops are a few cm
//!   higher); no shadows, no specular highlights.
//! * Sensor noise: 256 equiprobable Gaussian quantiles (tails clipped near
//!   ±2.9 σ), independent per pixel; no blur, no lens distortion.
//! * The gripper is invisible to the eye-in-hand camera (a real camera 40 mm
//!   off the axis would see a finger); neither camera renders shadows.
//! * The side camera draws each part as the convex hull of its projected
//!   top and bottom outlines: exact for convex parts and for the top row
//!   that `w` uses; it fills sideways see-through gaps of concave parts.
//! * The gripper: thin-finger contacts on the grasp axis line, collision
//!   (fingers and body as boxes) only checked when closing (a descent onto a
//!   part is not stopped by the arm), the part slides to centre between symmetric jaws, no torque or
//!   gravity check on an off-centre hold, parts never tip or bounce.
//! * Parts on the table do not collide with each other; a released part
//!   lands flat at the tool's (x, y) even on top of another.
//! * The arm moves instantly in simulated time (`move_time_s` per move,
//!   whatever the distance) and its error is a fixed scale and offset plus
//!   independent noise per move; no backlash, no dynamics.

mod cell;
mod config;
mod error;
mod geometry;
pub mod grasp;
mod parts;
mod raster;
mod render;
mod state;
mod tray;
mod world;

pub use cell::{SimArm, SimCamera, SimCell, SimGripper};
pub use config::{
    ArmConfig, ArmWorkspace, Bin, CameraFaults, EyeCameraConfig, Faults, JawConfig, MAX_IMAGE_SIDE,
    Nudge, Occlusion, SideCameraConfig, SimConfig, TableConfig,
};
pub use error::SimError;
pub use geometry::{Outline, P2};
pub use grasp::{GraspReason, GraspReport};
pub use parts::{LibraryPart, Part, PartClass};
pub use state::{PartId, PartLocation, PartPose, PartState};
pub use tray::{MAX_TRAY_PARTS, TOUCH_GAP_MM, Tray, TrayConfig, TrayPart, lay_out_tray};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
