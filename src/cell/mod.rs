//! The sorting cell of thesis §8.3: find, position, plan, grasp, classify, place.
//!
//! [`SortingCell`] drives any eye camera, side camera, arm and gripper that
//! implement the vgr-hal traits. For each part presented, [`SortingCell::sort_one`]
//!
//! 1. finds the part in the eye-in-hand view (else walks the search pattern,
//!    then reports [`Outcome::NoPart`]);
//! 2. positions over it with the configured strategy (the neural hybrid by
//!    default) until it is centred and `w` = 155 px above it in the side view;
//! 3. builds the boundary image and plans a grasp, with the gripper's opening
//!    converted from millimetres to pixels at that height, and turns the image
//!    grasp into an arm pose through the camera model (camera-to-gripper offset);
//! 4. turns to the grasp angle, descends and closes; if the jaws close on
//!    nothing it looks again and tries the next-best grasp once, then reports
//!    [`Outcome::GraspFailed`];
//! 5. classifies by compactness (Eq. 43) and places the part in the accept bin
//!    (right) or the reject bin (left);
//! 6. records everything in a [`PartRecord`], and — however the cycle ended —
//!    leaves the gripper open and the arm at home inside the envelope.
//!
//! Before sorting with a hybrid strategy, [`calibrate`] records and fits the
//! linear and neural calibrations on the cell's own devices, and
//! [`measure_grasp_correction`] measures the nominal camera model's residual
//! on a part at a known place ([`MotionConfig::grasp_correction_mm`]).
//! [`CellConfig`] holds every parameter (`examples/cell.toml` is the complete
//! commented default). With the `sim` feature, [`scenarios`] has the thesis'
//! five sorting scenarios and seeded random batches on vgr-sim.
//!
//! Frames: those of vgr-kinematics. The image grasp becomes an arm pose by
//! back-projecting its contacts through the eye camera model onto the plane
//! of the part's top face (its height from the side camera's `w`), which
//! applies the camera-to-gripper offset and the camera's heading; the tool
//! turns so the jaws (closing along [`GripperConfig::jaw_axis_rad`]) lie on
//! the grasp axis, choosing the half turn nearest the current heading.

mod calibrate;
mod classify;
mod config;
mod cycle;
mod error;
mod font;
mod geometry;
mod perception;
mod position;
mod record;
#[cfg(feature = "sim")]
pub mod scenarios;
mod search;
mod sequence;

pub use calibrate::{calibrate, measure_grasp_correction, quick_calibration_plan};
pub use classify::{Decision, classify};
pub use config::{
    BinConfig, BinsConfig, CellConfig, ClassifierConfig, Envelope, GraspingConfig, GripperConfig,
    MotionConfig, PositioningConfig, RetryConfig, SearchConfig, VisionConfig,
};
pub use error::CellError;
pub use geometry::{
    GraspPose, Pixel, grasp_pose, nearest_equivalent, part_top_height, px_per_mm_at_plane,
};
pub use perception::{Look, compactness_of_mask, look};
pub use record::{
    CycleFrames, Device, Event, GraspAttempt, GripResult, Observation, Outcome, PartRecord,
    SafeState, Stage,
};
pub use search::search_poses;
pub use sequence::{SequenceInput, compose_sequence, pick_frames, shrink_gray};

use std::sync::Arc;

/// The README's code is compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
struct ReadmeDoctests;

use vgr_hal::{Arm, Camera, Gripper};
use vgr_kinematics::ComputedKinematics;

/// The cell's four devices.
#[derive(Debug)]
pub struct Devices<E, S, A, G> {
    /// The eye-in-hand camera.
    pub eye: E,
    /// The fixed side camera.
    pub side: S,
    /// The arm.
    pub arm: A,
    /// The gripper.
    pub gripper: G,
}

/// A computed-kinematics model shared with the positioning loop.
pub type Kinematics = Arc<dyn ComputedKinematics + Send + Sync>;

/// The computed kinematics the hybrid strategies use for their first move.
#[derive(Default, Clone)]
pub struct Calibrations {
    /// The linear look-and-move calibration (§4.1): the look-and-move hybrid's
    /// model, and the neural hybrid's fallback outside the network's domain.
    pub linear: Option<Kinematics>,
    /// The neural calibration (§6.2): the neural hybrid's model.
    pub neural: Option<Kinematics>,
}

impl std::fmt::Debug for Calibrations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Calibrations")
            .field("linear", &self.linear.is_some())
            .field("neural", &self.neural.is_some())
            .finish()
    }
}

/// A time source for the record (the simulator's clock, or a real one), s.
pub type Clock<'k> = Box<dyn FnMut() -> f64 + 'k>;

/// The sorting cell: configuration, devices, calibrations.
///
/// On the simulated cell, with visual servoing (the hybrids need a
/// [`calibrate`] run first, as `examples/sorting_cell.rs` does):
///
/// ```
/// # #[cfg(feature = "sim")] {
/// use vgr::cell::scenarios::sim_devices;
/// use vgr::cell::{Calibrations, CellConfig, Decision, Outcome, SortingCell};
/// use vgr::servo::Strategy;
/// use vgr::sim::{LibraryPart, PartPose, SimCell, SimConfig};
///
/// let sim = SimCell::new(SimConfig::default(), 1)?;
/// sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(30.0, -10.0, 0.0))?;
///
/// let mut config = CellConfig::default();
/// config.positioning.strategy = Strategy::VisualServo;
/// let mut cell = SortingCell::new(config, sim_devices(&sim), Calibrations::default())?;
/// let record = cell.sort_one();
///
/// assert_eq!(record.outcome, Outcome::Sorted { decision: Decision::Accept });
/// assert!(record.compactness.is_some_and(|c| c < 1.05));
/// assert!(record.safe.is_safe());
/// assert_eq!(sim.bin_contents("accept").len(), 1);
/// # }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct SortingCell<'k, E, S, A, G> {
    config: CellConfig,
    devices: Devices<E, S, A, G>,
    calibrations: Calibrations,
    clock: Option<Clock<'k>>,
    next_index: usize,
}

impl<E, S, A, G> std::fmt::Debug for SortingCell<'_, E, S, A, G> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SortingCell")
            .field("config", &self.config)
            .field("calibrations", &self.calibrations)
            .field("next_index", &self.next_index)
            .finish_non_exhaustive()
    }
}

impl<'k, E, S, A, G> SortingCell<'k, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// A cell over `devices`. The configuration is validated, and the
    /// strategy's calibrations must be present: the look-and-move hybrid
    /// needs `linear`, the neural hybrid `neural` (and uses `linear` as its
    /// fallback when given).
    pub fn new(
        config: CellConfig,
        devices: Devices<E, S, A, G>,
        calibrations: Calibrations,
    ) -> Result<Self, CellError> {
        config.validate()?;
        position::check_calibrations(&config, &calibrations)?;
        Ok(Self {
            config,
            devices,
            calibrations,
            clock: None,
            next_index: 0,
        })
    }

    /// Records cycle times from `clock` (seconds, any origin).
    pub fn with_clock(mut self, clock: impl FnMut() -> f64 + 'k) -> Self {
        self.clock = Some(Box::new(clock));
        self
    }

    /// The configuration.
    pub fn config(&self) -> &CellConfig {
        &self.config
    }

    /// The devices, to inspect or adjust between cycles.
    pub fn devices_mut(&mut self) -> &mut Devices<E, S, A, G> {
        &mut self.devices
    }

    /// Gives the devices back.
    pub fn into_devices(self) -> Devices<E, S, A, G> {
        self.devices
    }

    /// Runs one cycle on the part in front of the cell and returns its full
    /// record. Never panics and never returns early: every ending is an
    /// [`Outcome`] in the record, and the cell is made safe afterwards
    /// ([`PartRecord::safe`]).
    pub fn sort_one(&mut self) -> PartRecord {
        let start = self.clock.as_mut().map(|c| c());
        let index = self.next_index;
        self.next_index += 1;
        let mut cycle = cycle::Cycle {
            cell: self,
            record: PartRecord::new(index),
            stage: Stage::Start,
        };
        let outcome = match cycle.run() {
            Ok(decision) => Outcome::Sorted { decision },
            Err(outcome) => outcome,
        };
        let safe = cycle.make_safe();
        let mut record = cycle.record;
        record.outcome = outcome;
        record.safe = safe;
        if let (Some(t0), Some(clock)) = (start, self.clock.as_mut()) {
            record.time_s = Some(clock() - t0);
        }
        record
    }
}
