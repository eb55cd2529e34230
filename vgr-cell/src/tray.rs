//! Clearing a tray of several parts, some touching (beyond the thesis'
//! one-part assumption): survey, choose a part by the configured order,
//! servo onto it while its neighbours stay in view (tracked by its position
//! on the table), plan a grasp whose fingers keep clear of the neighbours,
//! sort it, and look again, until nothing is left that the cell may choose.

use image::GrayImage;
use vgr_hal::{Arm, Camera, Gripper};

use crate::cell::SortingCell;
use crate::draw::{TrayPanel, compose_tray};
use crate::observer::{CycleObserver, FrameKind, NoObserver};
use crate::record::{CycleOutcome, PartRecord};
use crate::tray_cycle::{add_part, parts_named_by, same_chosen_part, same_part};
use crate::tray_state::TrayCycle;

/// Why a part was left on the table.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum LeftReason {
    /// Touching parts the vision could not separate: grasping the blob
    /// could take two parts at once, so the cell does not try.
    Merged,
    /// The cycles ran out (`tray.max_cycles`) before the cell came back to
    /// it: the last survey saw it, and nothing since has failed on it.
    OutOfCycles,
    /// The last survey saw it only cut by the edge of every view it had of
    /// it, even with the camera straight above it, so the cell never chose
    /// it.
    NeverWhole,
    /// The cell tried it this many times without sorting it; the last
    /// outcome's label.
    GaveUp {
        /// Cycles that chose it.
        attempts: u32,
        /// The last one's [`CycleOutcome::label`].
        last: String,
    },
}

/// A part left on the table, as far as the cell knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct LeftPart {
    /// Where it was seen, world mm (back-projected onto the parts' top
    /// plane).
    pub at: [f64; 2],
    /// Why it was left.
    pub reason: LeftReason,
}

/// How clearing the tray ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TrayEnd {
    /// The last survey found nothing the cell may choose: the table is
    /// clear, but for the parts in [`TrayRecord::left`].
    Cleared,
    /// A cycle failed before it chose a part (a device fault in the start
    /// or the survey): the cell stopped.
    Stopped,
    /// `tray.max_cycles` cycles ran.
    OutOfCycles,
}

/// Everything the cell did with one tray.
#[derive(Debug, Clone)]
pub struct TrayRecord {
    /// Every cycle, in order (the last survey that found nothing included).
    pub cycles: Vec<PartRecord>,
    /// What was left on the table, and why.
    pub left: Vec<LeftPart>,
    /// How it ended.
    pub end: TrayEnd,
}

impl TrayRecord {
    /// Cycles that sorted a part.
    pub fn sorted(&self) -> usize {
        self.cycles.iter().filter(|r| r.outcome.is_sorted()).count()
    }

    /// Sorted parts whose first grasp attempt held.
    pub fn sorted_first_try(&self) -> usize {
        self.cycles
            .iter()
            .filter(|r| r.outcome.is_sorted() && r.attempts.len() == 1)
            .count()
    }
}

impl<E, S, A, G> SortingCell<'_, E, S, A, G>
where
    E: Camera,
    S: Camera,
    A: Arm,
    G: Gripper,
{
    /// Clears the table: one cycle per part, chosen by `tray.order`, until
    /// the survey finds nothing left it may choose, at most
    /// `tray.max_cycles` cycles. A part it failed on more than
    /// `tray.retries_per_part` times is set aside until another part has
    /// been sorted (its neighbours may have been in the way). The parts it
    /// failed on since the last sort are left (set aside, or still waiting
    /// for another try when the cycles ran out), and so are blobs of
    /// touching parts it cannot separate. Never panics; every cycle ends safe, as
    /// [`SortingCell::sort_one`]'s do.
    #[must_use = "the record says what was sorted and what was left"]
    pub fn clear_table(&mut self) -> TrayRecord {
        self.clear_table_observed(&mut NoObserver)
    }

    /// [`SortingCell::clear_table`], handing every frame to `observer`.
    #[must_use = "the record says what was sorted and what was left"]
    pub fn clear_table_observed(&mut self, observer: &mut dyn CycleObserver) -> TrayRecord {
        let policy = self.config().tray;
        let mut cycles = Vec::new();
        let mut exclude: Vec<[f64; 2]> = Vec::new();
        let mut failures: Vec<([f64; 2], u32, String)> = Vec::new();
        let mut merged: Vec<[f64; 2]> = Vec::new();
        // What the last survey saw, less the part its cycle sorted.
        let mut on_table: Vec<[f64; 2]> = Vec::new();
        // What the last survey saw only cut by a frame's edge, even from
        // straight above.
        let mut never_whole: Vec<[f64; 2]> = Vec::new();
        let mut end = TrayEnd::OutOfCycles;
        for _ in 0..policy.max_cycles {
            let tray = TrayCycle {
                exclude: exclude.clone(),
                tracker: None,
                merged: Vec::new(),
                clipped: Vec::new(),
                never_whole: Vec::new(),
                part_top_mm: None,
                neighbour_tops: Vec::new(),
                seen: Vec::new(),
                surveyed: Vec::new(),
            };
            let (record, tray) = self.run_cycle(observer, Some(tray));
            let (chosen, seen_merged, seen) = match tray {
                Some(t) => {
                    never_whole = t.never_whole;
                    (t.tracker.map(|t| t.position()), t.merged, t.seen)
                }
                None => (None, Vec::new(), Vec::new()),
            };
            on_table = seen;
            let moved = matches!(
                record.outcome,
                CycleOutcome::Sorted { .. } | CycleOutcome::SetApart { .. }
            );
            if let (true, Some(at)) = (moved, chosen) {
                on_table.retain(|p| !same_part(p, &at));
            }
            if let CycleOutcome::SetApart { at } = record.outcome {
                on_table.push(at);
            }
            for m in seen_merged {
                add_part(&mut merged, m);
            }
            let outcome = record.outcome.clone();
            cycles.push(record);
            match (outcome, chosen) {
                (CycleOutcome::NoPart { .. }, _) => {
                    end = TrayEnd::Cleared;
                    break;
                }
                (CycleOutcome::Sorted { .. } | CycleOutcome::SetApart { .. }, _) => {
                    // The table changed: a part given up on because its
                    // neighbours were in the way may be reachable now.
                    exclude.clear();
                    failures.clear();
                }
                (other, Some(at)) => {
                    let label = other.label();
                    let k = match failures
                        .iter()
                        .position(|(p, _, _)| same_chosen_part(p, &at))
                    {
                        Some(k) => k,
                        None => {
                            failures.push((at, 0, String::new()));
                            failures.len() - 1
                        }
                    };
                    failures[k].1 += 1;
                    failures[k].2 = label;
                    if failures[k].1 > policy.retries_per_part {
                        exclude.push(at);
                    }
                }
                (_, None) => {
                    end = TrayEnd::Stopped;
                    break;
                }
            }
        }
        // Every part failed on since the last sort: set aside, or (when the
        // cycles ran out or the cell stopped) still waiting for its turn.
        let mut left: Vec<LeftPart> = failures
            .into_iter()
            .map(|(at, attempts, last)| LeftPart {
                at,
                reason: LeftReason::GaveUp { attempts, last },
            })
            .collect();
        // A blob seen merged in some survey may have split in a later view
        // and been sorted: only those the last survey still saw are left.
        merged.retain(|m| on_table.iter().any(|s| same_part(s, m)));
        left.extend(merged.into_iter().map(|at| LeftPart {
            at,
            reason: LeftReason::Merged,
        }));
        // The parts that no entry names: when the cycles ran out, any the
        // last survey saw; when it found nothing to choose, those it saw
        // only cut by a frame's edge. A blob of touching parts names each
        // part near it, any other entry the one part nearest it (a part
        // touching one given up on is another).
        let (unnamed, reason) = match end {
            TrayEnd::OutOfCycles => (on_table, LeftReason::OutOfCycles),
            TrayEnd::Cleared => (never_whole, LeftReason::NeverWhole),
            _ => (Vec::new(), LeftReason::OutOfCycles),
        };
        let named: Vec<[f64; 2]> = left
            .iter()
            .filter(|l| l.reason != LeftReason::Merged)
            .map(|l| l.at)
            .collect();
        let covered = parts_named_by(&named, &unnamed);
        let in_blob = |at: &[f64; 2]| {
            left.iter()
                .any(|l| l.reason == LeftReason::Merged && same_part(&l.at, at))
        };
        let rest: Vec<LeftPart> = unnamed
            .iter()
            .enumerate()
            .filter(|(i, at)| !covered.contains(i) && !in_blob(at))
            .map(|(_, &at)| LeftPart {
                at,
                reason: reason.clone(),
            })
            .collect();
        left.extend(rest);
        TrayRecord { cycles, left, end }
    }
}

/// The frames a tray's sequence picture shows: of each cycle, the frame in
/// which the survey chose its part and the frame its grasp was planned on.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrayFrames {
    /// Per cycle, in order: `(survey frame, planning frame)`.
    pub cycles: Vec<(Option<GrayImage>, Option<GrayImage>)>,
}

impl TrayFrames {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// The tray's sequence picture, frames reduced by `shrink`, four to a
    /// row: the tray as the first survey saw it, then for each cycle that
    /// planned a grasp the frame it planned on, the executed grasp drawn,
    /// captioned with the cycle's outcome.
    pub fn sequence_image(&self, record: &TrayRecord, title: &str, shrink: u32) -> image::RgbImage {
        let mut panels = vec![TrayPanel {
            label: "TRAY".into(),
            frame: self.cycles.first().and_then(|(found, _)| found.as_ref()),
            ..TrayPanel::default()
        }];
        for (k, (cycle, (_, planned))) in record.cycles.iter().zip(&self.cycles).enumerate() {
            let Some(planned) = planned else { continue };
            let outcome = match cycle.outcome {
                CycleOutcome::Sorted { grade } => format!("SORTED {grade}").to_uppercase(),
                ref other => other.label().to_uppercase(),
            };
            panels.push(TrayPanel {
                label: format!("{} {outcome}", k + 1),
                frame: Some(planned),
                grasp: cycle
                    .attempts
                    .last()
                    .map(|a| (a.contacts[0], a.contacts[1])),
                jaw_opening_px: cycle.jaw_opening_px(),
            });
        }
        compose_tray(title, &panels, 4, shrink)
    }
}

impl CycleObserver for TrayFrames {
    fn cycle_started(&mut self, _: usize) {
        self.cycles.push((None, None));
    }

    fn frame(&mut self, kind: FrameKind<'_>, image: &GrayImage) {
        let Some((found, planned)) = self.cycles.last_mut() else {
            return;
        };
        match kind {
            FrameKind::Found if found.is_none() => *found = Some(image.clone()),
            FrameKind::GraspPlanned => *planned = Some(image.clone()),
            _ => {}
        }
    }
}
