//! The vgr robot cell: the loop that talks to the `vgr-hal` devices and runs
//! the algorithm crates on what they see.
//!
//! * **Devices**: [`Devices`] bundles the eye-in-hand camera, the side
//!   camera, the arm and the gripper (any `vgr-hal` implementation:
//!   `vgr-sim`'s simulated cell, `vgr-drivers`, or your own).
//! * **Positioning** ([`positioning`]): a [`Positioner`](positioning::Positioner)
//!   drives the arm onto a target with the hybrid of thesis §4 and §6: one
//!   computed-kinematics move, then PD visual servoing.
//! * **Calibration** ([`calibrate`], [`record_and_fit`]): the reference pose,
//!   the linear grid (§4.1) and the two-box set (§6.2) recorded on the cell's
//!   own devices, and both models fitted; the result is a [`Calibration`].
//! * **The sorting cell** ([`SortingCell`], thesis §8.3), configured by a
//!   [`CellConfig`]; every cycle returns a [`PartRecord`] (plain data) whose
//!   [`CycleOutcome`] keeps the typed cause of a failure.
//! * **Observers** ([`CycleObserver`]): the frames of each cycle, handed to
//!   the caller as they are used; [`SequenceFrames`] keeps those of the
//!   nine-frame sequence picture ([`draw`]).
//!
//! Errors: one [`Error`] for everything, with hardware errors keeping the
//! device, the [`ErrorKind`](vgr_hal::ErrorKind) and the device's own error.
//!
//! # The cycle
//!
//! For each part presented, [`SortingCell::sort_one`]
//!
//! 1. finds the part in the eye-in-hand view (else walks the search pattern,
//!    then reports [`CycleOutcome::NoPart`]);
//! 2. positions over it with the configured strategy (the neural hybrid by
//!    default) until it is centred and `w` = 155 px above it in the side view;
//! 3. builds the boundary image and plans a grasp, with the gripper's opening
//!    converted from millimetres to pixels at that height, and turns the image
//!    grasp into an arm pose through the camera model (camera-to-gripper offset);
//! 4. turns to the grasp angle, descends and closes; if the jaws close on
//!    nothing it looks again and tries the next-best grasp once, then reports
//!    [`CycleOutcome::GraspFailed`]. A part that no grasp reaches with the
//!    jaws fully open is planned again with them pre-shaped to the grasp's
//!    width ([`GripperConfig::pre_shape`], `vgr_hal::Gripper::open_to`);
//! 5. classifies by compactness (Eq. 43) and places the part in the accept bin
//!    (right) or the reject bin (left);
//! 6. records everything in a [`PartRecord`], and — however the cycle ended —
//!    leaves the gripper open and the arm at home inside the envelope.
//!
//! Before sorting with a hybrid strategy, [`calibrate`] records and fits the
//! linear and neural calibrations on the cell's own devices, and
//! [`measure_grasp_correction`] measures the nominal camera model's residual
//! on a part at a known place ([`MotionConfig::grasp_correction_mm`]).
//! [`CellConfig`] holds every parameter (the `vgr` repository's
//! `examples/cell.toml` is the complete commented default).
//!
//! Frames: those of vgr-kinematics. The image grasp becomes an arm pose by
//! back-projecting its contacts through the eye camera model onto the plane
//! of the part's top face (its height from the side camera's `w`), which
//! applies the camera-to-gripper offset and the camera's heading; the tool
//! turns so the jaws (closing along [`GripperConfig::jaw_axis_rad`]) lie on
//! the grasp axis, choosing the half turn nearest the current heading.

mod calibration;
mod cell;
mod classify;
mod config;
mod cycle;
mod devices;
pub mod draw;
mod error;
mod geometry;
mod observer;
mod out_of_view;
mod perception;
mod position;
pub mod positioning;
mod record;
#[cfg(feature = "mcap")]
pub mod recording;
mod search;
mod set_apart;
mod tray;
mod tray_cycle;
mod tray_state;

pub use calibration::{
    Calibration, CalibrationModels, CalibrationPlan, CalibrationReport, GridSpec, ReferenceSearch,
    SharedKinematics, calibrate, find_reference, measure_grasp_correction, quick_calibration_plan,
    record_and_fit, record_samples,
};
pub use cell::{Clock, SortingCell};
pub use classify::{Grade, classify};
pub use config::{
    BinConfig, BinsConfig, CellConfig, ClassifierConfig, DEFAULT_BIN_HALF_SIZE_MM, GraspingConfig,
    GripperConfig, MAX_CAPTURE_RETRIES, MAX_GRASP_ATTEMPTS, MAX_LOST_RETRIES, MAX_SEARCH_RINGS,
    MAX_TRAY_CYCLES, MotionConfig, PickOrder, PositioningConfig, RetryConfig, SearchConfig,
    TrayPolicy, VisionConfig,
};
pub use devices::Devices;
pub use error::{Device, Error};
pub use geometry::{
    GraspPose, Pixel, grasp_pose, nearest_equivalent, part_top_height, px_per_mm_at_plane,
};
pub use observer::{CycleObserver, FrameKind, NoObserver, SequenceFrames};
pub use perception::{Look, compactness_of_mask, look};
pub use record::{
    CycleOutcome, Event, GraspAttempt, GripResult, NoGraspCause, PartFate, PartMeasurement,
    PartRecord, SafeState, Stage, Station,
};
pub use search::search_poses;
pub use tray::{LeftPart, LeftReason, TrayEnd, TrayFrames, TrayRecord};
pub use vgr_servo::Envelope;

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
