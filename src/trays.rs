//! Trays on the simulated cell (issue 15): lay out a seeded tray, clear it
//! with [`SortingCell::clear_table`], and score the run against the
//! simulator's world: where every part really is, whether it is in the
//! right bin, and every grasp in which a finger or the gripper's body met a
//! part other than the one between the jaws.

use vgr_cell::{
    Calibration, CellConfig, CycleObserver, Devices, LeftPart, LeftReason, NoObserver, SortingCell,
    TrayRecord,
};
use vgr_hal::{ErrorType, GripOutcome, Gripper, Opening};
use vgr_sim::{
    GraspReason, PartClass, PartLocation, SimArm, SimCamera, SimCell, SimGripper, Tray, TrayConfig,
    lay_out_tray,
};

/// A left entry this near a part's true position lists it, mm (the entry
/// is the part's centroid back-projected onto the parts' top plane).
const LISTED_WITHIN_MM: f64 = 45.0;

/// One tray's score, from the simulator's world.
#[derive(Debug, Clone)]
pub struct TrayScore {
    /// Parts laid out.
    pub parts: usize,
    /// Parts in a bin.
    pub sorted: usize,
    /// Parts in the bin their class calls for (intact cups: accept).
    pub correct: usize,
    /// Sorted parts whose first grasp attempt held.
    pub first_try: usize,
    /// Grasps in which a finger or the body landed on a part other than
    /// the one the jaws were closing on, or closed across two parts.
    pub neighbour_collisions: usize,
    /// Parts not in a bin that no entry of the record's `left` list names
    /// (an entry names the part nearest it within 45 mm of where the part
    /// really is; one for a blob of touching parts, every part that near):
    /// 0 when every part is accounted for.
    pub unaccounted: usize,
    /// The tray as laid out: its parts and their true gaps.
    pub tray: Tray,
    /// The cell's record.
    pub record: TrayRecord,
    /// The simulator's report of every close.
    pub grasps: Vec<vgr_sim::GraspReport>,
}

/// A simulated gripper that counts, from the simulator's own grasp report,
/// closes that met a neighbour.
pub struct CountingGripper {
    gripper: SimGripper,
    sim: SimCell,
    /// Closes in which a finger landed on a part other than the one nearest
    /// the tool, or the jaws closed across two parts.
    pub neighbour_collisions: usize,
    /// The simulator's report of every close, in order.
    pub reports: Vec<vgr_sim::GraspReport>,
}

impl ErrorType for CountingGripper {
    type Error = <SimGripper as ErrorType>::Error;
}

impl Gripper for CountingGripper {
    fn open(&mut self) -> Result<(), Self::Error> {
        self.gripper.open()
    }

    fn open_to(&mut self, width_mm: f64) -> Result<Opening, Self::Error> {
        self.gripper.open_to(width_mm)
    }

    fn close(&mut self) -> Result<GripOutcome, Self::Error> {
        let result = self.gripper.close();
        if let Some(report) = self.sim.last_grasp() {
            self.reports.push(report);
            let tool = self.sim.true_arm_pose();
            // The part the jaws were meant for: the table part nearest the tool point.
            let target = self
                .sim
                .parts_on_table()
                .into_iter()
                .chain(self.sim.held_part())
                .min_by(|a, b| {
                    let d = |p: &vgr_sim::PartState| (p.pose.x - tool.x).hypot(p.pose.y - tool.y);
                    d(a).total_cmp(&d(b))
                })
                .map(|p| p.id);
            match report.reason {
                GraspReason::FingerCollision { part } if Some(part) != target => {
                    self.neighbour_collisions += 1;
                }
                GraspReason::TwoParts => self.neighbour_collisions += 1,
                _ => {}
            }
        }
        result
    }
}

/// The simulator's devices with the counting gripper.
pub fn tray_devices(sim: &SimCell) -> Devices<SimCamera, SimCamera, SimArm, CountingGripper> {
    Devices::new(
        sim.eye_camera(),
        sim.side_camera(),
        sim.arm(),
        CountingGripper {
            gripper: sim.gripper(),
            sim: sim.clone(),
            neighbour_collisions: 0,
            reports: Vec::new(),
        },
    )
}

/// Lays out tray `seed` on `sim` and clears it with a cell of `config` and
/// `calibration`; scores the run against the simulator's world.
pub fn run_tray(
    sim: &SimCell,
    tray: &TrayConfig,
    seed: u64,
    config: &CellConfig,
    calibration: &Calibration,
) -> Result<TrayScore, Box<dyn std::error::Error>> {
    run_tray_observed(sim, tray, seed, config, calibration, &mut NoObserver)
}

/// [`run_tray`], handing every frame to `observer` (a [`vgr_cell::TrayFrames`]
/// keeps what the tray's sequence picture needs).
pub fn run_tray_observed(
    sim: &SimCell,
    tray: &TrayConfig,
    seed: u64,
    config: &CellConfig,
    calibration: &Calibration,
    observer: &mut dyn CycleObserver,
) -> Result<TrayScore, Box<dyn std::error::Error>> {
    let layout = lay_out_tray(sim, tray, seed)?;
    let clock = sim.clone();
    let mut cell = SortingCell::new(config.clone(), tray_devices(sim), calibration.clone())?
        .with_clock(move || clock.time().as_secs_f64());
    let record = cell.clear_table_observed(observer);
    let gripper = cell.into_devices().gripper;
    let collisions = gripper.neighbour_collisions;
    let mut score = TrayScore {
        parts: layout.parts.len(),
        sorted: 0,
        correct: 0,
        first_try: record.sorted_first_try(),
        neighbour_collisions: collisions,
        unaccounted: 0,
        tray: layout,
        record,
        grasps: gripper.reports,
    };
    let mut not_sorted = Vec::new();
    for part in &score.tray.parts {
        let state = sim
            .part(part.id)
            .ok_or("a tray part vanished from the simulator")?;
        match &state.location {
            PartLocation::Bin(bin) => {
                score.sorted += 1;
                let accept = state.part.class() == PartClass::IntactCup;
                if (bin == "accept") == accept {
                    score.correct += 1;
                }
            }
            _ => not_sorted.push([state.pose.x, state.pose.y]),
        }
    }
    score.unaccounted = unaccounted(&score.record.left, &not_sorted);
    Ok(score)
}

/// How many of the parts `not_sorted` (where they really are, world mm) no
/// entry of `left` names. An entry for a blob of touching parts names every
/// part within [`LISTED_WITHIN_MM`] of it; any other entry names one part,
/// the nearest within that distance, so a part touching one the cell gave
/// up on is not counted as listed by its neighbour's entry.
fn unaccounted(left: &[LeftPart], not_sorted: &[[f64; 2]]) -> usize {
    let distance = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let mut named = vec![false; not_sorted.len()];
    for l in left {
        let near = not_sorted
            .iter()
            .enumerate()
            .filter(|(_, p)| distance(p, &l.at) < LISTED_WITHIN_MM);
        if l.reason == LeftReason::Merged {
            for (i, _) in near {
                named[i] = true;
            }
        } else if let Some((i, _)) =
            near.min_by(|a, b| distance(a.1, &l.at).total_cmp(&distance(b.1, &l.at)))
        {
            named[i] = true;
        }
    }
    named.iter().filter(|n| !**n).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_entry_names_one_part_and_a_merged_blob_every_part_near_it() {
        let gave_up = |at| LeftPart {
            at,
            reason: LeftReason::GaveUp {
                attempts: 2,
                last: "no-grasp".into(),
            },
        };
        let merged = |at| LeftPart {
            at,
            reason: LeftReason::Merged,
        };
        // A plug given up on at (0, 0) and a crushed cup touching it 36 mm
        // away: the plug's entry names the plug only.
        let pair = [[1.0, 0.0], [36.0, 0.0]];
        assert_eq!(unaccounted(&[gave_up([0.0, 0.0])], &pair), 1);
        assert_eq!(
            unaccounted(&[gave_up([0.0, 0.0]), gave_up([34.0, 2.0])], &pair),
            0
        );
        // The two as one merged blob between them: both named.
        assert_eq!(unaccounted(&[merged([18.0, 0.0])], &pair), 0);
        // An entry far from every part names none.
        assert_eq!(unaccounted(&[gave_up([200.0, 0.0])], &pair), 2);
        assert_eq!(unaccounted(&[], &[]), 0);
    }
}
