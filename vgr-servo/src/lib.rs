//! PD image-based visual servoing with gain scheduling, and the hybrid
//! positioner: one computed-kinematics move, then servoing (thesis §4.2, §4.3).
//!
//! Pure: measurement in, command out. No files, clocks, threads or printing.
//!
//! * [`PdServo`]: `Δpose = −J⁻¹(s)·(Kp·e + Kd·(e − e_prev))`, `e = s − s*`.
//! * [`GainSchedule`]: Table 1's two gain sets, switching inside the
//!   15-pixel square; [`gains`] explains how the gains are scaled.
//! * [`ServoConfig`]: tolerances, iteration limit, step limit, [`Envelope`].
//! * [`HybridPositioner`]: [`Strategy`], phases LookAndMove → Coarse → Fine →
//!   Converged, typed [`PositioningOutcome`]s, every iteration in a [`RunTrace`].
//! * [`FeatureJacobian`]: the geometry boundary (the inverse interaction
//!   matrix); implemented for vgr-kinematics' `ServoGeometry` (the derived
//!   4-DOF matrix) and for a [`ConstantJacobian`].
//! * [`SideDepthScaling`]: the side camera's perspective correction of the
//!   computed move.

mod config;
mod error;
pub mod gains;
mod jacobian;
mod pd;
mod positioner;

pub use config::{Envelope, MAX_ITERATIONS, ServoConfig};
pub use error::ServoError;
pub use gains::{GainSchedule, Gains, THESIS_GAIN_SCALE};
pub use jacobian::{ConstantJacobian, FeatureJacobian};
pub use pd::{FeatureError, PdServo, Phase, ServoCommand};
pub use positioner::{
    HybridPositioner, IterationRecord, KinematicsSource, Measurement, NextStep, PositioningOutcome,
    RunTrace, SideDepthScaling, Strategy,
};

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
