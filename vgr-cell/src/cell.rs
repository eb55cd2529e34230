//! [`SortingCell`]: the devices, the configuration and the calibration, and
//! one cycle per part (the steps are in `cycle`).

use vgr_hal::{Arm, Camera, Gripper};

use crate::calibration::Calibration;
use crate::config::CellConfig;
use crate::cycle;
use crate::devices::Devices;
use crate::error::Error;
use crate::observer::{CycleObserver, NoObserver};
use crate::record::{CycleOutcome, PartRecord, Stage};

/// A time source for the record (the simulator's clock, or a real one), s.
/// `Send`, so a cell over `Send` devices can run on its own thread.
pub type Clock<'k> = Box<dyn FnMut() -> f64 + Send + 'k>;

/// The sorting cell: configuration, devices, calibration.
///
/// The cell is `Send` when its devices are, so it can run on a thread of
/// its own. On the simulated cell, with visual servoing (the hybrids need a
/// [`calibrate`](crate::calibrate) run first, as the `vgr` facade's
/// `sorting_cell` example does):
///
/// ```
/// use vgr_cell::{Calibration, CellConfig, Devices, Grade, SortingCell};
/// use vgr_servo::Strategy;
/// use vgr_sim::{LibraryPart, PartPose, SimCell, SimConfig};
///
/// let sim = SimCell::new(SimConfig::default(), 1)?;
/// sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(30.0, -10.0, 0.0))?;
/// let devices = Devices::new(sim.eye_camera(), sim.side_camera(), sim.arm(), sim.gripper());
///
/// let mut config = CellConfig::default();
/// config.positioning.strategy = Strategy::VisualServo;
/// let mut cell = SortingCell::new(config, devices, Calibration::default())?;
/// // Over Send devices the cell is Send: it may run on a thread of its own.
/// fn is_send<T: Send>(_: &T) {}
/// is_send(&cell);
/// let record = cell.sort_one();
///
/// assert_eq!(record.outcome.grade(), Some(Grade::Accept));
/// assert!(record.compactness.is_some_and(|c| c < 1.05));
/// assert!(record.safe.is_safe());
/// assert_eq!(sim.bin_contents("accept").len(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct SortingCell<'k, E, S, A, G> {
    config: CellConfig,
    devices: Devices<E, S, A, G>,
    calibration: Calibration,
    clock: Option<Clock<'k>>,
    next_index: usize,
}

impl<E, S, A, G> std::fmt::Debug for SortingCell<'_, E, S, A, G> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SortingCell")
            .field("config", &self.config)
            .field("calibration", &self.calibration)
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
    /// strategy's model must be present: the look-and-move hybrid needs
    /// `calibration.linear`, the neural hybrid `calibration.neural` (and uses
    /// `linear` as its fallback when given).
    pub fn new(
        config: CellConfig,
        devices: Devices<E, S, A, G>,
        calibration: Calibration,
    ) -> Result<Self, Error> {
        config.validate()?;
        calibration.check_for(config.positioning.strategy)?;
        Ok(Self {
            config,
            devices,
            calibration,
            clock: None,
            next_index: 0,
        })
    }

    /// Records cycle times from `clock` (seconds, any origin).
    #[must_use]
    pub fn with_clock(mut self, clock: impl FnMut() -> f64 + Send + 'k) -> Self {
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

    /// The calibration the hybrid strategies use.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Runs one cycle on the part in front of the cell and returns its full
    /// record. Never panics and never returns early: every ending is a
    /// [`CycleOutcome`] in the record, and the cell is made safe afterwards
    /// ([`PartRecord::safe`]). No frame is kept; see
    /// [`SortingCell::sort_one_observed`].
    #[must_use = "the record says how the cycle ended"]
    pub fn sort_one(&mut self) -> PartRecord {
        self.sort_one_observed(&mut NoObserver)
    }

    /// [`SortingCell::sort_one`], handing every frame the cycle uses to
    /// `observer` (e.g. a [`SequenceFrames`](crate::SequenceFrames) for the
    /// sequence picture).
    #[must_use = "the record says how the cycle ended"]
    pub fn sort_one_observed(&mut self, observer: &mut dyn CycleObserver) -> PartRecord {
        self.run_cycle(observer, None).0
    }

    /// One cycle, for a single part or (with `tray`) a tray's next part;
    /// gives the tray state back with what the survey saw and chose.
    pub(crate) fn run_cycle(
        &mut self,
        observer: &mut dyn CycleObserver,
        tray: Option<crate::tray_state::TrayCycle>,
    ) -> (PartRecord, Option<crate::tray_state::TrayCycle>) {
        let start = self.clock.as_mut().map(|c| c());
        let index = self.next_index;
        self.next_index += 1;
        observer.cycle_started(index);
        let mut cycle = cycle::Cycle {
            config: &self.config,
            calibration: &self.calibration,
            devices: &mut self.devices,
            observer,
            record: PartRecord::new(index),
            stage: Stage::Start,
            holding: false,
            jaws_pre_shaped: false,
            tray,
        };
        let outcome = match cycle.run() {
            Ok(grade) => CycleOutcome::Sorted { grade },
            Err(outcome) => outcome,
        };
        let safe = cycle.make_safe();
        let tray = cycle.tray.take();
        let mut record = cycle.record;
        record.outcome = outcome;
        record.safe = safe;
        if let (Some(t0), Some(clock)) = (start, self.clock.as_mut()) {
            record.time_s = Some(clock() - t0);
        }
        (record, tray)
    }
}
