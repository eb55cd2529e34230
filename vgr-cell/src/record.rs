//! What the cell did with a part: the typed outcome and the full record.

use std::sync::Arc;

use vgr_grasp::{PlanReport, Rejection};
use vgr_hal::ErrorKind;
use vgr_kinematics::WorldPose;
use vgr_vision::VisionError;

use crate::classify::Grade;
use crate::error::{Device, Error};
use crate::geometry::{GraspPose, Pixel};

/// The step of the cycle something happened in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Stage {
    /// Opening the gripper and going home.
    Start,
    /// Looking for a part (home view, then the search pattern).
    Search,
    /// Moving onto the part (computed move, then servoing).
    Positioning,
    /// Imaging the part at the grasp height, classifying, planning.
    Planning,
    /// Turning, descending, closing.
    Grasping,
    /// Lifting, carrying and releasing.
    Placing,
    /// Going back to a safe state after the cycle.
    Recovery,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Start => "start",
            Stage::Search => "search",
            Stage::Positioning => "positioning",
            Stage::Planning => "planning",
            Stage::Grasping => "grasping",
            Stage::Placing => "placing",
            Stage::Recovery => "recovery",
        })
    }
}

/// Where a move of the cycle was going; names the pose an
/// [`CycleOutcome::Unreachable`] refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Station {
    /// The home pose.
    Home,
    /// A pose of the search pattern.
    SearchPose,
    /// The pose the grasp image was taken at (back to it for a retry).
    ObservationPose,
    /// Above the grasp, turned to its angle.
    GraspApproach,
    /// The grasp itself, fingertips at the grasp height.
    GraspPose,
    /// Back up after a grasp that closed on nothing.
    LiftAfterEmptyGrasp,
    /// Up to the carry height with the part.
    Lift,
    /// Over the bin at the carry height.
    OverBin,
    /// Down to the bin's release height.
    ReleaseHeight,
    /// Up from the bin after the release.
    LiftFromBin,
    /// Over the free spot a part is set down at, at the carry height.
    OverFreeSpot,
    /// Down to the free spot, the part's underside at the table.
    SetDownHeight,
    /// Up from the free spot after setting the part down.
    LiftFromFreeSpot,
}

impl std::fmt::Display for Station {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Station::Home => "home",
            Station::SearchPose => "search pose",
            Station::ObservationPose => "observation pose",
            Station::GraspApproach => "grasp approach",
            Station::GraspPose => "grasp pose",
            Station::LiftAfterEmptyGrasp => "lift after an empty grasp",
            Station::Lift => "lift",
            Station::OverBin => "over the bin",
            Station::ReleaseHeight => "release height",
            Station::LiftFromBin => "lift from the bin",
            Station::OverFreeSpot => "over the free spot",
            Station::SetDownHeight => "set-down height",
            Station::LiftFromFreeSpot => "lift from the free spot",
        })
    }
}

/// Why a plan holds no executable grasp: the planner's statistics in brief.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NoGraspCause {
    /// Candidate grasps evaluated.
    pub candidates: usize,
    /// The deepest quadtree level planned.
    pub final_level: u8,
    /// The cost of the best collision-free grasp, when there was one (it
    /// was above the acceptance cost, or not in force closure).
    pub best_cost: Option<f64>,
    /// Candidates rejected.
    pub rejected: usize,
    /// The most frequent rejection.
    pub dominant: Option<Rejection>,
}

impl NoGraspCause {
    /// The summary of `plan`.
    pub fn of(plan: &PlanReport) -> Self {
        let r = plan.rejections();
        Self {
            candidates: plan.candidates(),
            final_level: plan.final_level(),
            best_cost: plan.best.map(|g| g.cost),
            rejected: r.total(),
            dominant: r.dominant(),
        }
    }
}

impl std::fmt::Display for NoGraspCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} candidates to level {}, ",
            self.candidates, self.final_level
        )?;
        match self.best_cost {
            Some(c) => write!(f, "best cost {c:.2}")?,
            None => f.write_str("none collision-free")?,
        }
        write!(
            f,
            "; rejected {} (dominant: {:?})",
            self.rejected, self.dominant
        )
    }
}

/// How a cycle ended. The endings that are failures keep their typed cause
/// (an [`Error`], with `source()` down to the device's or the member
/// crate's own error), so a caller can tell a diverging run from an unsafe
/// one, or a camera timeout from an arm fault, without reading text.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum CycleOutcome {
    /// The part was grasped, classified and placed in its bin.
    Sorted {
        /// Accept (right bin) or reject (left bin).
        grade: Grade,
    },
    /// No part was found at home or anywhere on the search pattern.
    NoPart {
        /// Search poses visited after the home view.
        poses_searched: usize,
    },
    /// The part was seen, then disappeared from view.
    PartLost {
        /// Where it was lost.
        stage: Stage,
    },
    /// On a tray, the part at the grasp height was not seen alone: the
    /// piece where it lies has an area unlike the part's (it is merged with
    /// a touching neighbour in this view), so it was neither graded nor
    /// grasped.
    NotAlone {
        /// The piece's area over the part's, both scaled to one depth.
        area_ratio: f64,
    },
    /// Positioning ended without reaching the grasp pose. The cause is
    /// [`Error::NotConverged`] (not converged, diverging, or a command the
    /// servo refused as unsafe, with the run's outcome), [`Error::Servo`] or
    /// [`Error::Kinematics`] (a step or a model refused), or an invalid
    /// configuration.
    PositioningFailed {
        /// Why.
        cause: Arc<Error>,
    },
    /// The planner found no acceptable grasp on the part.
    NoGrasp {
        /// The planner's statistics.
        cause: NoGraspCause,
    },
    /// The only grasps were for pre-shaped jaws, and the gripper opened
    /// wider than asked (fully: it cannot pre-shape); the jaws did not come
    /// down. Implement [`vgr_hal::Gripper::open_to`] for the gripper, or set
    /// `gripper.pre_shape` to false.
    CannotPreshape {
        /// The opening asked for, mm.
        asked_mm: f64,
        /// The opening the gripper reported, mm (`None`: fully).
        opened_mm: Option<f64>,
    },
    /// On a tray, the part was seen alone only split off touching parts,
    /// so its outline there could not grade it: it was grasped and set
    /// down alone on a free spot of the table, to be graded and sorted
    /// once it is seen whole.
    SetApart {
        /// Where it was set down, world mm.
        at: [f64; 2],
    },
    /// Every grasp attempt closed on nothing.
    GraspFailed {
        /// How many were tried.
        attempts: usize,
    },
    /// A pose the cycle needed lies outside the safe envelope; it was not sent.
    Unreachable {
        /// What the pose was for.
        station: Station,
        /// The pose.
        pose: WorldPose,
    },
    /// A device reported an error; the cause is an [`Error::Hardware`]
    /// with the device, the kind and the device's error.
    HardwareFault {
        /// Where in the cycle.
        stage: Stage,
        /// The error.
        cause: Arc<Error>,
    },
    /// A vision, planning or camera-model computation failed on the frame it
    /// was given.
    VisionFault {
        /// Where in the cycle.
        stage: Stage,
        /// The error.
        cause: Arc<Error>,
    },
}

impl CycleOutcome {
    /// True for [`CycleOutcome::Sorted`].
    pub fn is_sorted(&self) -> bool {
        matches!(self, CycleOutcome::Sorted { .. })
    }

    /// The grade, when the part was sorted.
    pub fn grade(&self) -> Option<Grade> {
        match self {
            CycleOutcome::Sorted { grade } => Some(*grade),
            _ => None,
        }
    }

    /// The typed cause of a failure, when it has one.
    pub fn cause(&self) -> Option<&Error> {
        match self {
            CycleOutcome::PositioningFailed { cause }
            | CycleOutcome::HardwareFault { cause, .. }
            | CycleOutcome::VisionFault { cause, .. } => Some(cause),
            _ => None,
        }
    }

    /// The device and error kind of a [`CycleOutcome::HardwareFault`].
    pub fn hardware(&self) -> Option<(Device, ErrorKind)> {
        match self {
            CycleOutcome::HardwareFault { cause, .. } => cause.hardware_kind(),
            _ => None,
        }
    }

    /// A short label for tables.
    pub fn label(&self) -> String {
        match self {
            CycleOutcome::Sorted { grade } => format!("sorted:{grade}"),
            CycleOutcome::NoPart { .. } => "no-part".into(),
            CycleOutcome::PartLost { stage } => format!("part-lost:{stage}"),
            CycleOutcome::NotAlone { .. } => "not-alone".into(),
            CycleOutcome::PositioningFailed { .. } => "positioning-failed".into(),
            CycleOutcome::NoGrasp { .. } => "no-grasp".into(),
            CycleOutcome::CannotPreshape { .. } => "cannot-preshape".into(),
            CycleOutcome::SetApart { .. } => "set-apart".into(),
            CycleOutcome::GraspFailed { .. } => "grasp-failed".into(),
            CycleOutcome::Unreachable { .. } => "unreachable".into(),
            CycleOutcome::HardwareFault { cause, .. } => match cause.hardware_kind() {
                Some((device, kind)) => format!("fault:{device}:{kind}"),
                None => "fault".into(),
            },
            CycleOutcome::VisionFault { stage, .. } => format!("vision-fault:{stage}"),
        }
    }
}

impl std::fmt::Display for CycleOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CycleOutcome::Sorted { grade } => write!(f, "sorted ({grade})"),
            CycleOutcome::NoPart { poses_searched } => {
                write!(
                    f,
                    "no part in view at home or {poses_searched} search poses"
                )
            }
            CycleOutcome::PartLost { stage } => write!(f, "part lost from view during {stage}"),
            CycleOutcome::NotAlone { area_ratio } => write!(
                f,
                "the part is not seen alone at the grasp height (the piece there has {area_ratio:.2} times its area)"
            ),
            CycleOutcome::PositioningFailed { cause } => write!(f, "positioning failed: {cause}"),
            CycleOutcome::NoGrasp { cause } => write!(f, "no acceptable grasp: {cause}"),
            CycleOutcome::SetApart { at } => write!(
                f,
                "set apart at ({:.0}, {:.0}) mm: seen only split off touching parts, it is graded once seen whole",
                at[0], at[1]
            ),
            CycleOutcome::CannotPreshape {
                asked_mm,
                opened_mm,
            } => {
                let opened = opened_mm.map_or("fully".into(), |w| format!("to {w:.1} mm"));
                write!(
                    f,
                    "the grasp needs the jaws pre-shaped to {asked_mm:.1} mm, and the gripper opened {opened}; the jaws did not come down"
                )
            }
            CycleOutcome::GraspFailed { attempts } => {
                write!(f, "grasp failed: {attempts} attempt(s) closed on nothing")
            }
            CycleOutcome::Unreachable { station, pose } => {
                write!(f, "{station} at {pose:?} is outside the envelope; not sent")
            }
            CycleOutcome::HardwareFault { stage, cause } => {
                write!(f, "{cause} (during {stage})")
            }
            CycleOutcome::VisionFault { stage, cause } => {
                write!(f, "vision failed during {stage}: {cause}")
            }
        }
    }
}

/// Something worth knowing that did not end the cycle.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum Event {
    /// A capture timed out and was retried.
    FrameDropped {
        /// Which camera.
        device: Device,
        /// Where in the cycle.
        stage: Stage,
    },
    /// A capture for the observer failed (the cycle went on).
    SnapshotFailed {
        /// The device's error.
        cause: Arc<Error>,
    },
    /// No part at home; the search pattern found one at this pose.
    FoundBySearch {
        /// The search pose that saw it.
        pose: WorldPose,
    },
    /// A grasp attempt closed on nothing.
    GraspEmpty {
        /// Attempt number, from 1.
        attempt: usize,
    },
    /// The first plan stopped early with no executable grasp, so the cell
    /// planned again through every quadtree level.
    ReplannedAllLevels,
    /// The retry's plan held no grasp but the ones already tried.
    NoOtherGrasp {
        /// The plan's statistics.
        cause: NoGraspCause,
    },
    /// The target could not be measured.
    TargetNotMeasured {
        /// Where in the cycle.
        stage: Stage,
        /// Why.
        cause: VisionError,
    },
    /// On a tray, the top of a part out of the planning frame that the
    /// gripper's body could meet was measured from straight above it.
    TopMeasured {
        /// The part, world mm (as the survey located it).
        at: [f64; 2],
        /// Its top, mm; `None` when it was not seen alone in both frames
        /// (the tallest part's height is then assumed).
        top_mm: Option<f64>,
    },
    /// Something went wrong while making the cell safe after the cycle.
    RecoveryProblem {
        /// The device's error.
        cause: Arc<Error>,
    },
}

/// What the gripper reported after closing.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GripResult {
    /// Holding a part with the jaws this far apart, mm.
    Holding {
        /// Jaw separation, mm.
        width_mm: f64,
    },
    /// Closed on nothing.
    Empty,
}

/// One grasp attempt.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GraspAttempt {
    /// The contacts in the image the grasp was planned on, px.
    pub contacts: [Pixel; 2],
    /// The planner's cost for it (Eq. 29).
    pub cost: f64,
    /// The quadtree level it was found at.
    pub level: u8,
    /// The arm pose that executed it.
    pub pose: GraspPose,
    /// The jaw opening the plan came down with, px in the planning image
    /// ([`vgr_grasp::Grasp::opening`]: the fully open jaws, or pre-shaped
    /// ones); 0 in records made before it was kept.
    #[cfg_attr(feature = "serde", serde(default))]
    pub opening_px: f64,
    /// What the gripper said.
    pub result: GripResult,
}

/// The state the cell was left in after the cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SafeState {
    /// The gripper acknowledged `open()`.
    pub gripper_open: bool,
    /// The pose the arm reported last (`None` if it did not answer).
    pub arm_pose: Option<WorldPose>,
    /// That pose lies inside the envelope.
    pub inside_envelope: bool,
    /// That pose is the home pose (within 0.5 mm and 0.01 rad). The
    /// recovery retries a failed move once; an arm that still refuses is
    /// left where it stopped, and this says so.
    pub at_home: bool,
}

impl SafeState {
    /// Gripper open and arm inside the envelope: nothing held, nothing
    /// outside the box the cell may move in. The arm need not be home
    /// ([`SafeState::at_home`]).
    pub fn is_safe(&self) -> bool {
        self.gripper_open && self.inside_envelope
    }
}

/// Where the part ended up, as far as the cell can know from what its
/// devices reported.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum PartFate {
    /// The gripper never reported holding it: it is where it was (on the
    /// table, perhaps pushed by an empty grasp), or was never found.
    NotPicked,
    /// Released at the bin's release height, as planned.
    Placed {
        /// The bin.
        bin: Grade,
    },
    /// Let go by the recovery after a fault, with the tool over this bin's
    /// opening: the part fell into it.
    DroppedInBin {
        /// The bin under the tool.
        bin: Grade,
        /// The tool's pose when the gripper opened.
        pose: WorldPose,
    },
    /// Let go by the recovery after a fault, with the tool over no bin:
    /// the part fell below this pose (onto the table, or off it).
    DroppedAt {
        /// The tool's pose when the gripper opened.
        pose: WorldPose,
    },
    /// Set down on a free spot of the table, on purpose
    /// ([`CycleOutcome::SetApart`]).
    SetDown {
        /// The tool's pose when the gripper opened.
        pose: WorldPose,
    },
    /// Let go by the recovery while the arm did not report its pose.
    DroppedSomewhere,
    /// Still in the gripper: it did not acknowledge opening.
    StillHeld,
}

impl PartFate {
    /// A short label for tables: `not-picked`, `placed:accept`,
    /// `dropped-in-bin:reject`, `dropped-at`, `set-down`,
    /// `dropped-somewhere`, `still-held`.
    pub fn label(&self) -> String {
        match self {
            PartFate::NotPicked => "not-picked".into(),
            PartFate::Placed { bin } => format!("placed:{bin}"),
            PartFate::DroppedInBin { bin, .. } => format!("dropped-in-bin:{bin}"),
            PartFate::DroppedAt { .. } => "dropped-at".into(),
            PartFate::SetDown { .. } => "set-down".into(),
            PartFate::DroppedSomewhere => "dropped-somewhere".into(),
            PartFate::StillHeld => "still-held".into(),
        }
    }

    /// The bin the part is in, if it is in one.
    pub fn bin(&self) -> Option<Grade> {
        match self {
            PartFate::Placed { bin } | PartFate::DroppedInBin { bin, .. } => Some(*bin),
            _ => None,
        }
    }
}

impl std::fmt::Display for PartFate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PartFate::NotPicked => f.write_str("not picked"),
            PartFate::Placed { bin } => write!(f, "placed in the {bin} bin"),
            PartFate::DroppedInBin { bin, .. } => {
                write!(f, "released over the {bin} bin in recovery")
            }
            PartFate::DroppedAt { pose } => write!(
                f,
                "released in recovery at ({:.1}, {:.1}, {:.1}) mm, over no bin",
                pose.x, pose.y, pose.z
            ),
            PartFate::SetDown { pose } => write!(
                f,
                "set down on a free spot at ({:.1}, {:.1}) mm",
                pose.x, pose.y
            ),
            PartFate::DroppedSomewhere => f.write_str("released in recovery, arm pose unknown"),
            PartFate::StillHeld => f.write_str("still in the gripper"),
        }
    }
}

/// What the cell measured on the part at the grasp height.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PartMeasurement {
    /// The tool pose the grasp image was taken at.
    pub pose: WorldPose,
    /// Side-camera gap between tool point and part top, px.
    pub w_px: f64,
    /// Height of the part's top face, mm (from `w_px`, or on a tray from
    /// the eye camera's change of scale).
    pub part_top_mm: f64,
    /// How far below the top face the fingertips close, mm:
    /// `motion.grasp_depth_mm` or half the part's height, whichever is
    /// less, or on a tray `tray.shallowest_grasp_mm` when only that clears
    /// the neighbours.
    #[cfg_attr(feature = "serde", serde(default))]
    pub grasp_depth_mm: f64,
    /// Eye-camera scale on the part's top face, px/mm.
    pub px_per_mm: f64,
    /// Target centroid in the eye image, px.
    pub centroid: Pixel,
    /// Target area, px.
    pub area_px: f64,
}

/// Everything the cell did with one part: plain data, no images (the
/// frames go to the [`CycleObserver`](crate::CycleObserver) the caller passes).
#[derive(Debug, Clone)]
pub struct PartRecord {
    /// Position in the run, from 0.
    pub index: usize,
    /// How the cycle ended.
    pub outcome: CycleOutcome,
    /// The roundness grade (taken before grasping; `None` if the cycle
    /// ended before the part was measured).
    pub grade: Option<Grade>,
    /// Compactness p²/(4πA) of the hole-free silhouette at the grasp height.
    pub compactness: Option<f64>,
    /// Search poses visited after the home view.
    pub search_poses: usize,
    /// The positioning run: every iteration with phase, poses, image state,
    /// error and time (for a run a device error ended, the iterations up
    /// to it, with no outcome).
    pub positioning: Option<vgr_servo::RunTrace>,
    /// The measurements at the grasp height.
    pub measurement: Option<PartMeasurement>,
    /// The grasp plan of the last attempt (levels, samples, ranked grasps).
    pub plan: Option<vgr_grasp::PlanReport>,
    /// The gripper opening in pixels the plan used.
    pub gripper_px: Option<vgr_grasp::Gripper>,
    /// Observations and plans a retry superseded, oldest first (the last
    /// ones are in `measurement` and `plan`).
    pub earlier_plans: Vec<(PartMeasurement, vgr_grasp::PlanReport)>,
    /// Every grasp attempt, in order.
    pub attempts: Vec<GraspAttempt>,
    /// Things that happened without ending the cycle, in order.
    pub events: Vec<Event>,
    /// Where the part ended up.
    pub fate: PartFate,
    /// The state the cell was left in.
    pub safe: SafeState,
    /// Simulated (or device) time the cycle took, s; `None` without a clock.
    pub time_s: Option<f64>,
}

impl PartRecord {
    /// The jaw opening, px in the planning image, the last grasp attempt
    /// came down with (pre-shaped or full); the planner gripper's full one
    /// when no attempt keeps it.
    pub fn jaw_opening_px(&self) -> Option<f64> {
        self.attempts
            .last()
            .map(|a| a.opening_px)
            .filter(|&o| o > 0.0)
            .or(self.gripper_px.map(|g| g.max_opening))
    }

    pub(crate) fn new(index: usize) -> Self {
        Self {
            index,
            outcome: CycleOutcome::NoPart { poses_searched: 0 },
            grade: None,
            compactness: None,
            search_poses: 0,
            positioning: None,
            measurement: None,
            plan: None,
            gripper_px: None,
            earlier_plans: Vec::new(),
            attempts: Vec::new(),
            events: Vec::new(),
            fate: PartFate::NotPicked,
            safe: SafeState {
                gripper_open: false,
                arm_pose: None,
                inside_envelope: false,
                at_home: false,
            },
            time_s: None,
        }
    }

    /// Positioning iterations (moves commanded), if positioning ran.
    pub fn positioning_iterations(&self) -> Option<usize> {
        self.positioning
            .as_ref()
            .map(|t| t.records.iter().filter(|r| r.commanded.is_some()).count())
    }

    /// The grasp that closed on the part, if any.
    pub fn successful_attempt(&self) -> Option<&GraspAttempt> {
        self.attempts
            .iter()
            .find(|a| matches!(a.result, GripResult::Holding { .. }))
    }
}
