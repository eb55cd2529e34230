//! A fault campaign: seeded sorting cycles on the simulated cell with random
//! fault knobs and random valid configurations, each checked against the
//! simulator's world (not the cell's own record): the cell is left safe,
//! the part is where the record says, the record is complete, and the cycle
//! ends within a bound on simulated time.
//!
//! `tests/fault_campaign.rs` runs 200 cycles on every `cargo test`;
//! `cargo run --release --example fault_campaign -- --cycles 5000` runs the
//! long version.
//!
//! ```no_run
//! use vgr::campaign::{CampaignSpec, run_campaign};
//! use vgr::scenarios::{calibrate_on_fresh_sim, small_calibration_plan};
//!
//! let calibration = calibrate_on_fresh_sim(11, &Default::default(), &small_calibration_plan())?;
//! let report = run_campaign(&CampaignSpec { seed: 1, cycles: 20 }, &calibration);
//! assert!(report.violations.is_empty(), "{:?}", report.violations);
//! # Ok::<(), vgr::cell::Error>(())
//! ```

use std::collections::BTreeMap;

use vgr_cell::{
    Calibration, CellConfig, CycleOutcome, Device, Devices, Event, Grade, GripResult, PartFate,
    PartRecord, SortingCell, Stage,
};
use vgr_hal::{Camera, ErrorKind, ErrorType, Frame};
use vgr_servo::Strategy;
use vgr_sim::{
    CameraFaults, Faults, LibraryPart, Nudge, Occlusion, PartId, PartLocation, PartPose, SimCamera,
    SimCell, SimConfig,
};

use crate::scenarios::{SORTING_PARTS, SplitMix, random_scenarios};

/// No cycle of the campaign may take longer than this, simulated seconds.
///
/// The campaign's configurations allow at most 2 search rings (16 poses),
/// 30 servo iterations, 3 grasp attempts and 3 capture retries; at the
/// simulator's pace (about 1–2 s per move, 0.1 s per frame) the slowest
/// such cycle is well under 5 minutes.
pub const MAX_CYCLE_S: f64 = 300.0;

/// Which campaign to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CampaignSpec {
    /// The campaign's seed: cycle `i` draws everything from `seed` and `i`.
    pub seed: u64,
    /// How many cycles.
    pub cycles: usize,
}

/// How many cycles had each fault knob set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounts {
    /// Listed eye-camera timeouts.
    pub eye_drops: usize,
    /// Listed side-camera timeouts.
    pub side_drops: usize,
    /// Random timeouts on either camera (a drop probability).
    pub random_drops: usize,
    /// Noise bursts on the eye camera.
    pub noise_bursts: usize,
    /// The part vanishing.
    pub vanish: usize,
    /// An occluder in the eye camera's view.
    pub occlusion: usize,
    /// An arm fault on one move.
    pub arm_fault: usize,
    /// The part pushed after a move.
    pub nudge: usize,
}

impl FaultCounts {
    /// Knobs set over all cycles.
    pub fn total(&self) -> usize {
        self.eye_drops
            + self.side_drops
            + self.random_drops
            + self.noise_bursts
            + self.vanish
            + self.occlusion
            + self.arm_fault
            + self.nudge
    }
}

/// One broken invariant.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The cycle, from 0.
    pub cycle: usize,
    /// What was wrong.
    pub what: String,
}

/// What a campaign found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CampaignReport {
    /// Cycles run.
    pub cycles: usize,
    /// Cycles with a part on the table (the others tested the empty table).
    pub with_part: usize,
    /// Fault knobs set, by kind.
    pub faults: FaultCounts,
    /// Cycles by outcome label ([`CycleOutcome::label`]).
    pub outcomes: BTreeMap<String, usize>,
    /// Cycles by where the record says the part went ([`PartFate::label`]).
    pub fates: BTreeMap<String, usize>,
    /// Dropped frames the cameras served (and the records listed).
    pub dropped_frames: usize,
    /// The longest cycle, simulated seconds.
    pub max_cycle_s: f64,
    /// Every broken invariant; empty when the cell behaved.
    pub violations: Vec<Violation>,
}

/// Runs the campaign: one fresh simulated cell per cycle, so each cycle's
/// faults count captures and moves from 1.
pub fn run_campaign(spec: &CampaignSpec, calibration: &Calibration) -> CampaignReport {
    let mut report = CampaignReport {
        cycles: spec.cycles,
        ..CampaignReport::default()
    };
    for cycle in 0..spec.cycles {
        let mut rng = SplitMix::stream(spec.seed, cycle as u64);
        let drawn = draw_cycle(&mut rng);
        count_faults(&drawn.faults, &mut report.faults);
        let mut fail = |what: String| report.violations.push(Violation { cycle, what });
        let sim = match SimCell::new(SimConfig::default(), rng.next_u64()) {
            Ok(sim) => sim,
            Err(e) => {
                fail(format!("the simulator refused its defaults: {e}"));
                continue;
            }
        };
        if let Err(e) = sim.set_faults(drawn.faults.clone()) {
            fail(format!("drawn faults are invalid: {e}"));
            continue;
        }
        let id = match drawn.part {
            Some((part, pose)) => match sim.place_part(part.part(), pose) {
                Ok(id) => Some(id),
                Err(e) => {
                    fail(format!("drawn part does not fit: {e}"));
                    continue;
                }
            },
            None => None,
        };
        report.with_part += usize::from(id.is_some());
        let devices = Devices::new(
            TimeoutCounting::new(sim.eye_camera()),
            TimeoutCounting::new(sim.side_camera()),
            sim.arm(),
            sim.gripper(),
        );
        let clock = sim.clone();
        let mut cell = match SortingCell::new(drawn.config.clone(), devices, calibration.clone()) {
            Ok(cell) => cell.with_clock(move || clock.time().as_secs_f64()),
            Err(e) => {
                fail(format!("drawn configuration is invalid: {e}"));
                continue;
            }
        };
        let record = cell.sort_one();
        let devices = cell.into_devices();
        let timeouts = [devices.eye.timeouts, devices.side.timeouts];
        *report.outcomes.entry(record.outcome.label()).or_default() += 1;
        *report.fates.entry(record.fate.label()).or_default() += 1;
        report.dropped_frames += timeouts[0] + timeouts[1];
        report.max_cycle_s = report.max_cycle_s.max(record.time_s.unwrap_or(0.0));
        for what in check_cycle(&sim, &drawn.config, id, &record, timeouts) {
            fail(what);
        }
    }
    report
}

/// Every invariant of one finished cycle, checked against the simulator's
/// world; returns what was broken.
fn check_cycle(
    sim: &SimCell,
    config: &CellConfig,
    id: Option<PartId>,
    record: &PartRecord,
    timeouts: [usize; 2],
) -> Vec<String> {
    let mut broken = Vec::new();
    let outcome = &record.outcome;
    let mut check = |ok: bool, what: String| {
        if !ok {
            broken.push(format!("{what} (outcome: {outcome})"));
        }
    };

    // Safe: nothing held, the gripper open, the arm inside the envelope,
    // and the record's safe state the world's.
    let held = sim.held_part();
    check(
        held.is_none() || record.fate == PartFate::StillHeld,
        format!("the gripper still holds {held:?}"),
    );
    let opening = sim.gripper_opening();
    check(
        opening == sim.config().gripper.max_opening,
        format!("the gripper is {opening} mm open"),
    );
    let pose = sim.encoder_pose();
    check(
        config.envelope.contains(&pose),
        format!("the arm is outside the envelope at {pose:?}"),
    );
    check(
        record.safe.is_safe(),
        format!("the record says unsafe: {:?}", record.safe),
    );
    let near = |a: &vgr_kinematics::WorldPose, b: &vgr_kinematics::WorldPose| {
        (a.x - b.x).hypot(a.y - b.y).hypot(a.z - b.z) <= 0.5 && (a.theta - b.theta).abs() <= 0.01
    };
    check(
        record.safe.arm_pose.is_some_and(|p| near(&p, &pose)),
        format!(
            "the record's arm pose {:?} is not the arm's {pose:?}",
            record.safe.arm_pose
        ),
    );
    check(
        record.safe.at_home == near(&pose, &config.motion.home),
        format!("at_home = {} with the arm at {pose:?}", record.safe.at_home),
    );

    // The part is where the record says.
    match id.and_then(|id| sim.part(id)) {
        None => check(
            record.fate == PartFate::NotPicked && !outcome.is_sorted(),
            format!("no part, yet {}", record.fate),
        ),
        Some(part) => {
            let bin_name = |g: Grade| match g {
                Grade::Accept => "accept",
                Grade::Reject => "reject",
            };
            let consistent = match (&part.location, record.fate) {
                (PartLocation::Bin(name), fate) => fate.bin().is_some_and(|g| bin_name(g) == name),
                (PartLocation::Held, fate) => fate == PartFate::StillHeld,
                (PartLocation::Table | PartLocation::Gone, PartFate::NotPicked) => true,
                (
                    PartLocation::Table | PartLocation::Floor,
                    PartFate::DroppedAt { .. } | PartFate::SetDown { .. },
                ) => true,
                (_, PartFate::DroppedSomewhere) => true,
                _ => false,
            };
            check(
                consistent,
                format!(
                    "the part is {:?} but the record says {}",
                    part.location, record.fate
                ),
            );
            if let CycleOutcome::Sorted { grade } = outcome {
                check(
                    record.fate == PartFate::Placed { bin: *grade },
                    format!("sorted as {grade} but the part was {}", record.fate),
                );
            }
        }
    }

    // The record is complete.
    let stage = end_stage(outcome);
    if matches!(
        stage,
        Some(Stage::Positioning | Stage::Planning | Stage::Grasping | Stage::Placing)
    ) {
        check(
            record.positioning.is_some(),
            "positioning ran but its trace is missing".into(),
        );
    }
    if record.grade.is_some() {
        check(
            record.measurement.is_some() && record.plan.is_some() && record.compactness.is_some(),
            "graded without its measurement, plan or compactness".into(),
        );
    }
    match outcome {
        CycleOutcome::Sorted { .. } => check(
            record.successful_attempt().is_some(),
            "sorted without a successful grasp attempt".into(),
        ),
        CycleOutcome::GraspFailed { attempts } => check(
            record.attempts.len() == *attempts
                && record
                    .attempts
                    .iter()
                    .all(|a| a.result == GripResult::Empty),
            format!(
                "{attempts} failed attempts, {} recorded",
                record.attempts.len()
            ),
        ),
        _ => {}
    }
    if record.fate != PartFate::NotPicked {
        check(
            record.successful_attempt().is_some(),
            format!("{} without a grasp that held", record.fate),
        );
    }
    for (device, served) in [
        (Device::EyeCamera, timeouts[0]),
        (Device::SideCamera, timeouts[1]),
    ] {
        let listed = record
            .events
            .iter()
            .filter(|e| matches!(e, Event::FrameDropped { device: d, .. } if *d == device))
            .count();
        check(
            listed == served,
            format!("{device} served {served} timeouts, the record lists {listed}"),
        );
    }

    // Bounded in time.
    match record.time_s {
        Some(t) => check(
            t.is_finite() && (0.0..=MAX_CYCLE_S).contains(&t),
            format!("the cycle took {t} s"),
        ),
        None => check(false, "no cycle time with a clock".into()),
    }
    broken
}

/// The stage a cycle ended in, when its outcome names one.
fn end_stage(outcome: &CycleOutcome) -> Option<Stage> {
    match outcome {
        CycleOutcome::Sorted { .. } => Some(Stage::Placing),
        CycleOutcome::NoPart { .. } => Some(Stage::Search),
        CycleOutcome::PartLost { stage }
        | CycleOutcome::HardwareFault { stage, .. }
        | CycleOutcome::VisionFault { stage, .. } => Some(*stage),
        CycleOutcome::PositioningFailed { .. } => Some(Stage::Positioning),
        CycleOutcome::NoGrasp { .. } => Some(Stage::Planning),
        CycleOutcome::GraspFailed { .. } | CycleOutcome::CannotPreshape { .. } => {
            Some(Stage::Grasping)
        }
        _ => None,
    }
}

/// One cycle's draw.
struct DrawnCycle {
    part: Option<(LibraryPart, PartPose)>,
    faults: Faults,
    config: CellConfig,
}

fn draw_cycle(rng: &mut SplitMix) -> DrawnCycle {
    // The part: usually in the home view, sometimes far off (the search
    // finds it), sometimes none.
    let part = match rng.below(20) {
        0 => None,
        1 | 2 => {
            let part = SORTING_PARTS[rng.below(SORTING_PARTS.len() as u64) as usize];
            let pose = PartPose::new(-125.0 + 10.0 * rng.unit(), -20.0 + 40.0 * rng.unit(), 0.0);
            Some((part, pose))
        }
        _ => random_scenarios(rng.next_u64(), 1)
            .pop()
            .map(|s| (s.part, s.pose)),
    };

    let mut faults = Faults::default();
    if rng.chance(0.3) {
        faults.eye.dropped = drops(rng, 14);
    }
    if rng.chance(0.15) {
        faults.side.dropped = drops(rng, 10);
    }
    if rng.chance(0.1) {
        let camera = if rng.chance(0.5) {
            &mut faults.eye
        } else {
            &mut faults.side
        };
        camera.drop_probability = 0.05 + 0.15 * rng.unit();
    }
    if rng.chance(0.1) {
        faults.eye = CameraFaults {
            noise_bursts: vec![1 + rng.below(12), 1 + rng.below(12)],
            burst_sigma: 10.0 + 30.0 * rng.unit(),
            ..faults.eye
        };
    }
    if rng.chance(0.08) {
        faults.vanish_at_eye_capture = Some(1 + rng.below(10));
    }
    if rng.chance(0.08) {
        let (u, v) = (600.0 * rng.unit(), 440.0 * rng.unit());
        let size = 40.0 + 120.0 * rng.unit();
        faults.occlusion = Some(Occlusion {
            from_capture: 1 + rng.below(8),
            rect: [u, v, u + size, v + size],
            gray: rng.below(256) as u8,
        });
    }
    if rng.chance(0.25) {
        faults.arm_fault_at_move = Some(1 + rng.below(40));
    }
    if rng.chance(0.1) {
        faults.nudge = Some(Nudge {
            at_move: 2 + rng.below(20),
            dx: 50.0 * rng.unit() - 25.0,
            dy: 50.0 * rng.unit() - 25.0,
            dtheta: rng.unit() - 0.5,
        });
    }

    let mut config = CellConfig::default();
    config.retries.capture_retries = rng.below(4) as u32;
    config.retries.grasp_attempts = 1 + rng.below(3) as u32;
    config.positioning.lost_retries = rng.below(3) as usize;
    config.search.rings = rng.below(3) as u32;
    config.grasping.retry_all_levels = rng.chance(0.5);
    config.positioning.strategy = match rng.below(3) {
        0 => Strategy::VisualServo,
        1 => Strategy::LookAndMoveHybrid,
        _ => Strategy::NeuralHybrid,
    };
    DrawnCycle {
        part,
        faults,
        config,
    }
}

/// One to three capture indices up to `last`; half the time a run of three
/// in a row, which outlasts the default two retries.
fn drops(rng: &mut SplitMix, last: u64) -> Vec<u64> {
    let first = 1 + rng.below(last);
    if rng.chance(0.5) {
        vec![first, first + 1, first + 2]
    } else {
        let mut v: Vec<u64> = (0..1 + rng.below(3)).map(|_| 1 + rng.below(last)).collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

fn count_faults(f: &Faults, counts: &mut FaultCounts) {
    counts.eye_drops += usize::from(!f.eye.dropped.is_empty());
    counts.side_drops += usize::from(!f.side.dropped.is_empty());
    counts.random_drops +=
        usize::from(f.eye.drop_probability > 0.0 || f.side.drop_probability > 0.0);
    counts.noise_bursts += usize::from(!f.eye.noise_bursts.is_empty());
    counts.vanish += usize::from(f.vanish_at_eye_capture.is_some());
    counts.occlusion += usize::from(f.occlusion.is_some());
    counts.arm_fault += usize::from(f.arm_fault_at_move.is_some());
    counts.nudge += usize::from(f.nudge.is_some());
}

/// A simulated camera that counts the timeouts it served: the ground truth
/// the record's dropped-frame events are checked against.
struct TimeoutCounting {
    camera: SimCamera,
    timeouts: usize,
}

impl TimeoutCounting {
    fn new(camera: SimCamera) -> Self {
        Self {
            camera,
            timeouts: 0,
        }
    }
}

impl ErrorType for TimeoutCounting {
    type Error = <SimCamera as ErrorType>::Error;
}

impl Camera for TimeoutCounting {
    fn capture(&mut self) -> Result<Frame, Self::Error> {
        let result = self.camera.capture();
        if let Err(e) = &result
            && vgr_hal::Error::kind(e) == ErrorKind::Timeout
        {
            self.timeouts += 1;
        }
        result
    }
}
