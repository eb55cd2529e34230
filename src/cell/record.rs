//! What the cell did with a part: the typed outcome and the full record.

use vgr_hal::ErrorKind;

pub use crate::error::Device;
use vgr_kinematics::WorldPose;

use super::classify::Decision;
use super::geometry::{GraspPose, Pixel};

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

/// How a cycle ended.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Outcome {
    /// The part was grasped, classified and placed in its bin.
    Sorted {
        /// Accept (right bin) or reject (left bin).
        decision: Decision,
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
    /// Positioning ended without reaching the grasp pose (not converged,
    /// diverging, or a command the servo refused as unsafe).
    PositioningFailed {
        /// What the positioner said.
        reason: String,
    },
    /// The planner found no acceptable grasp on the part.
    NoGrasp {
        /// Why (the planner's statistics, in brief).
        reason: String,
    },
    /// Every grasp attempt closed on nothing.
    GraspFailed {
        /// How many were tried.
        attempts: usize,
    },
    /// A pose the cycle needed lies outside the safe envelope; it was not sent.
    Unreachable {
        /// What the pose was for.
        what: String,
        /// The pose.
        pose: WorldPose,
    },
    /// A device reported an error.
    HardwareFault {
        /// Which device.
        device: Device,
        /// The error's kind.
        kind: ErrorKind,
        /// Where in the cycle.
        stage: Stage,
        /// The device's message.
        message: String,
    },
    /// A vision or planning computation failed on the frame it was given.
    VisionFault {
        /// Where in the cycle.
        stage: Stage,
        /// The error.
        message: String,
    },
}

impl Outcome {
    /// True for [`Outcome::Sorted`].
    pub fn is_sorted(&self) -> bool {
        matches!(self, Outcome::Sorted { .. })
    }

    /// A short label for tables.
    pub fn label(&self) -> String {
        match self {
            Outcome::Sorted { decision } => format!("sorted:{decision}"),
            Outcome::NoPart { .. } => "no-part".into(),
            Outcome::PartLost { stage } => format!("part-lost:{stage}"),
            Outcome::PositioningFailed { .. } => "positioning-failed".into(),
            Outcome::NoGrasp { .. } => "no-grasp".into(),
            Outcome::GraspFailed { .. } => "grasp-failed".into(),
            Outcome::Unreachable { .. } => "unreachable".into(),
            Outcome::HardwareFault { device, kind, .. } => format!("fault:{device}:{kind}"),
            Outcome::VisionFault { stage, .. } => format!("vision-fault:{stage}"),
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Sorted { decision } => write!(f, "sorted ({decision})"),
            Outcome::NoPart { poses_searched } => {
                write!(
                    f,
                    "no part in view at home or {poses_searched} search poses"
                )
            }
            Outcome::PartLost { stage } => write!(f, "part lost from view during {stage}"),
            Outcome::PositioningFailed { reason } => write!(f, "positioning failed: {reason}"),
            Outcome::NoGrasp { reason } => write!(f, "no acceptable grasp: {reason}"),
            Outcome::GraspFailed { attempts } => {
                write!(f, "grasp failed: {attempts} attempt(s) closed on nothing")
            }
            Outcome::Unreachable { what, pose } => {
                write!(f, "{what} at {pose:?} is outside the envelope; not sent")
            }
            Outcome::HardwareFault {
                device,
                kind,
                stage,
                message,
            } => write!(f, "{device} {kind} during {stage}: {message}"),
            Outcome::VisionFault { stage, message } => {
                write!(f, "vision failed during {stage}: {message}")
            }
        }
    }
}

/// Something worth knowing that did not end the cycle.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Event {
    /// A capture timed out and was retried.
    FrameDropped {
        /// Which camera.
        device: Device,
        /// Where in the cycle.
        stage: Stage,
    },
    /// A capture for the sequence picture failed (the cycle went on).
    SnapshotFailed {
        /// The device's message.
        message: String,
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
        /// The plan's statistics, in brief.
        reason: String,
    },
    /// The target could not be measured (why, in the vision's words).
    TargetNotMeasured {
        /// Where in the cycle.
        stage: Stage,
        /// The vision error.
        reason: String,
    },
    /// Something went wrong while making the cell safe after the cycle.
    RecoveryProblem {
        /// What.
        message: String,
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
}

impl SafeState {
    /// Gripper open and arm inside the envelope.
    pub fn is_safe(&self) -> bool {
        self.gripper_open && self.inside_envelope
    }
}

/// What the cell measured on the part at the grasp height.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Observation {
    /// The tool pose the grasp image was taken at.
    pub pose: WorldPose,
    /// Side-camera gap between tool point and part top, px.
    pub w_px: f64,
    /// Height of the part's top face, mm (from `w_px`).
    pub part_top_mm: f64,
    /// Eye-camera scale on the part's top face, px/mm.
    pub px_per_mm: f64,
    /// Target centroid in the eye image, px.
    pub centroid: Pixel,
    /// Target area, px.
    pub area_px: f64,
}

/// The images a cycle keeps for its sequence picture.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CycleFrames {
    /// Every eye-camera frame from finding the part to the end of positioning.
    pub servo: Vec<image::GrayImage>,
    /// The eye-camera frame the (last) grasp was planned on.
    pub grasp: Option<image::GrayImage>,
    /// Eye-camera frames of the grasp itself, labelled ("TURNED" over the
    /// grasp, "LIFTED" with the part): they fill the first six panels of the
    /// sequence when positioning took fewer than six frames.
    pub grasping: Vec<(String, image::GrayImage)>,
    /// The side-camera frame `w` was measured on at the grasp height.
    pub side: Option<image::GrayImage>,
}

/// Everything the cell did with one part.
#[derive(Debug, Clone)]
pub struct PartRecord {
    /// Position in the run, from 0.
    pub index: usize,
    /// How the cycle ended.
    pub outcome: Outcome,
    /// The roundness decision (taken before grasping; `None` if the cycle
    /// ended before the part was measured).
    pub decision: Option<Decision>,
    /// Compactness p²/(4πA) of the hole-free silhouette at the grasp height.
    pub compactness: Option<f64>,
    /// Search poses visited after the home view.
    pub search_poses: usize,
    /// The positioning run: every iteration with phase, poses, image state,
    /// error and time.
    pub positioning: Option<vgr_servo::RunTrace>,
    /// The measurements at the grasp height.
    pub observation: Option<Observation>,
    /// The grasp plan of the last attempt (levels, samples, ranked grasps).
    pub plan: Option<vgr_grasp::PlanReport>,
    /// The gripper opening in pixels the plan used.
    pub gripper_px: Option<vgr_grasp::Gripper>,
    /// Observations and plans a retry superseded, oldest first (the last
    /// ones are in `observation` and `plan`).
    pub earlier_plans: Vec<(Observation, vgr_grasp::PlanReport)>,
    /// Every grasp attempt, in order.
    pub attempts: Vec<GraspAttempt>,
    /// Things that happened without ending the cycle, in order.
    pub events: Vec<Event>,
    /// The state the cell was left in.
    pub safe: SafeState,
    /// Simulated (or device) time the cycle took, s; `None` without a clock.
    pub time_s: Option<f64>,
    /// Images for the sequence picture.
    pub frames: CycleFrames,
}

impl PartRecord {
    pub(crate) fn new(index: usize) -> Self {
        Self {
            index,
            outcome: Outcome::NoPart { poses_searched: 0 },
            decision: None,
            compactness: None,
            search_poses: 0,
            positioning: None,
            observation: None,
            plan: None,
            gripper_px: None,
            earlier_plans: Vec::new(),
            attempts: Vec::new(),
            events: Vec::new(),
            safe: SafeState {
                gripper_open: false,
                arm_pose: None,
                inside_envelope: false,
            },
            time_s: None,
            frames: CycleFrames::default(),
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

    /// The nine-frame sequence picture of this cycle (thesis Figs. 41–45),
    /// each frame reduced by `shrink`.
    pub fn sequence_image(&self, title: &str, shrink: u32) -> image::RgbImage {
        let samples: Vec<(Pixel, Pixel)> = self
            .plan
            .as_ref()
            .map(|p| {
                p.samples
                    .iter()
                    .filter_map(|s| s.p2.map(|p2| (s.p1, p2)))
                    .collect()
            })
            .unwrap_or_default();
        let chosen = self.attempts.last().map(|a| (a.contacts[0], a.contacts[1]));
        let mut extra = Vec::with_capacity(self.frames.grasping.len() + 1);
        if let (Some(side), Some(obs)) = (&self.frames.side, &self.observation) {
            extra.push((format!("SIDE W={:.0}", obs.w_px), side.clone()));
        }
        extra.extend(self.frames.grasping.iter().cloned());
        let input = super::sequence::SequenceInput {
            title: title.to_string(),
            servo_frames: &self.frames.servo,
            extra_frames: &extra,
            grasp_frame: self.frames.grasp.as_ref(),
            samples: &samples,
            chosen,
            jaw_opening_px: self.gripper_px.map(|g| g.max_opening),
            decision: match self.outcome {
                Outcome::Sorted { decision } => Some(decision),
                _ => None,
            },
            outcome: self.outcome.label().to_uppercase(),
        };
        super::sequence::compose_sequence(&input, shrink)
    }
}
