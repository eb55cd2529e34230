//! Observers: the frames of a cycle, handed to whoever the caller passes.
//!
//! A [`PartRecord`](crate::PartRecord) is plain data and keeps no image.
//! The cell hands every frame it uses to a [`CycleObserver`] instead, at the
//! moment it uses it; [`SortingCell::sort_one`](crate::SortingCell::sort_one)
//! passes [`NoObserver`], so nothing is kept unless the caller asks.
//! [`SequenceFrames`] keeps what the nine-frame sequence picture needs
//! ([`SequenceFrames::sequence_image`]); a recorder or a live display
//! implements the trait the same way.

use image::GrayImage;
use vgr_kinematics::WorldPose;

use crate::draw::{SequenceInput, compose_sequence};
use crate::geometry::Pixel;
use crate::record::{CycleOutcome, PartRecord};

/// Which frame of the cycle an observer is handed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum FrameKind<'a> {
    /// The eye-camera frame in which the part was found (at home or on the
    /// search pattern).
    Found,
    /// An eye-camera frame of the positioning run, at the pose it was taken.
    Positioning {
        /// Iteration index, from 0.
        index: usize,
        /// The arm's pose.
        pose: WorldPose,
    },
    /// The eye-camera frame a grasp was planned on.
    GraspPlanned,
    /// The side-camera frame `w` was measured on at the grasp height.
    SideAtGrasp,
    /// An eye-camera frame taken only to show the grasp ("TURNED #1",
    /// "LIFTED", "RELEASED").
    Snapshot {
        /// What it shows.
        label: &'a str,
    },
}

/// Receives the frames of each cycle as the cell uses them.
pub trait CycleObserver {
    /// A new cycle starts; `index` is the record's index.
    fn cycle_started(&mut self, index: usize) {
        let _ = index;
    }

    /// A frame the cell captured, and what it was for.
    fn frame(&mut self, kind: FrameKind<'_>, image: &GrayImage);
}

impl<T: CycleObserver + ?Sized> CycleObserver for &mut T {
    fn cycle_started(&mut self, index: usize) {
        (**self).cycle_started(index);
    }
    fn frame(&mut self, kind: FrameKind<'_>, image: &GrayImage) {
        (**self).frame(kind, image);
    }
}

/// Both observers see every cycle and frame, the first one first.
impl<A: CycleObserver, B: CycleObserver> CycleObserver for (A, B) {
    fn cycle_started(&mut self, index: usize) {
        self.0.cycle_started(index);
        self.1.cycle_started(index);
    }
    fn frame(&mut self, kind: FrameKind<'_>, image: &GrayImage) {
        self.0.frame(kind, image);
        self.1.frame(kind, image);
    }
}

/// Keeps nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl CycleObserver for NoObserver {
    fn frame(&mut self, _: FrameKind<'_>, _: &GrayImage) {}
}

/// The frames of the last cycle that the sequence picture shows (thesis
/// Figs. 41–45). Cleared when a new cycle starts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SequenceFrames {
    /// The frame that found the part, then the positioning frames after the
    /// first (the first is taken at the same pose as the finding one).
    pub servo: Vec<GrayImage>,
    /// The eye-camera frame the (last) grasp was planned on.
    pub grasp: Option<GrayImage>,
    /// Labelled eye-camera frames of the grasp itself ("TURNED" over the
    /// grasp, "LIFTED" with the part): they fill the first six panels of the
    /// sequence when positioning took fewer than six frames.
    pub grasping: Vec<(String, GrayImage)>,
    /// The side-camera frame `w` was measured on at the grasp height.
    pub side: Option<GrayImage>,
    positioning_frames: usize,
}

impl SequenceFrames {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// The nine-frame sequence picture of the cycle these frames came from,
    /// with the grasps of its `record`, each frame reduced by `shrink`.
    pub fn sequence_image(&self, record: &PartRecord, title: &str, shrink: u32) -> image::RgbImage {
        let samples: Vec<(Pixel, Pixel)> = record
            .plan
            .as_ref()
            .map(|p| {
                p.samples
                    .iter()
                    .filter_map(|s| s.p2.map(|p2| (s.p1, p2)))
                    .collect()
            })
            .unwrap_or_default();
        let chosen = record
            .attempts
            .last()
            .map(|a| (a.contacts[0], a.contacts[1]));
        let mut extra = Vec::with_capacity(self.grasping.len() + 1);
        if let (Some(side), Some(m)) = (&self.side, &record.measurement) {
            extra.push((format!("SIDE W={:.0}", m.w_px), side.clone()));
        }
        extra.extend(self.grasping.iter().cloned());
        let input = SequenceInput {
            title: title.to_string(),
            servo_frames: &self.servo,
            extra_frames: &extra,
            grasp_frame: self.grasp.as_ref(),
            samples: &samples,
            chosen,
            jaw_opening_px: record.jaw_opening_px(),
            grade: match record.outcome {
                CycleOutcome::Sorted { grade } => Some(grade),
                _ => None,
            },
            outcome: record.outcome.label().to_uppercase(),
        };
        compose_sequence(&input, shrink)
    }
}

impl CycleObserver for SequenceFrames {
    fn cycle_started(&mut self, _: usize) {
        *self = Self::default();
    }

    fn frame(&mut self, kind: FrameKind<'_>, image: &GrayImage) {
        match kind {
            FrameKind::Found => self.servo.push(image.clone()),
            FrameKind::Positioning { .. } => {
                // The first positioning frame repeats the view that found
                // the part (same pose), which is already the first panel.
                if self.positioning_frames > 0 || self.servo.is_empty() {
                    self.servo.push(image.clone());
                }
                self.positioning_frames += 1;
            }
            FrameKind::GraspPlanned => self.grasp = Some(image.clone()),
            FrameKind::SideAtGrasp => self.side = Some(image.clone()),
            FrameKind::Snapshot { label } => self.grasping.push((label.to_string(), image.clone())),
        }
    }
}
