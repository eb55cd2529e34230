//! Recording a cell run and replaying it (feature `mcap`).
//!
//! A recorded run is one MCAP file: the devices' calls, written by
//! [`vgr_drivers::record::Recorded`] wrappers around the cell's devices,
//! and the cell's own channels, written by a [`CellRecorder`]:
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/cell/config` | `vgr.CellConfig` | the configuration, once at the start |
//! | `/cell/calibration` | `vgr.CalibrationModels` | the fitted models, once at the start |
//! | `/cell/cycle` | `vgr.CycleStart` | the start of each cycle: its index and the caller's note |
//! | `/cell/record` | `vgr.CycleSummary` | each cycle's record: outcome, grade, trajectory, attempts, events, fate, safe state, time |
//! | `/eye/annotations` | `foxglove.ImageAnnotations` | each plan on the eye frame it was planned on: the grasp's contacts and finger footprints, the attempts' contacts |
//!
//! [`replay`] runs the recorded cycles again through a [`SortingCell`] on
//! [`vgr_drivers::replay`] devices, with the recorded configuration (or
//! another) and models, and compares every cycle's summary with the
//! recorded one.

use serde::{Deserialize, Serialize};
use vgr_drivers::record::{CameraRole, RecordError, Recorder, foxglove_time, schemas};
use vgr_drivers::replay::{CYCLE_TOPIC, Divergence, ReplayLog, Tolerance};
use vgr_grasp::Grasp;

use crate::calibration::CalibrationModels;
use crate::cell::SortingCell;
use crate::classify::Grade;
use crate::config::CellConfig;
use crate::devices::Devices;
use crate::error::Error;
use crate::observer::{CycleObserver, FrameKind};
use crate::record::{GraspAttempt, PartFate, PartMeasurement, PartRecord, SafeState};

/// The cell's topics.
pub mod topics {
    /// The configuration.
    pub const CONFIG: &str = "/cell/config";
    /// The fitted models.
    pub const CALIBRATION: &str = "/cell/calibration";
    /// The start of a cycle.
    pub const CYCLE: &str = super::CYCLE_TOPIC;
    /// A cycle's record.
    pub const RECORD: &str = "/cell/record";
    /// The grasp plans on the eye frames.
    pub const ANNOTATIONS: &str = "/eye/annotations";
}

/// `vgr.CycleStart`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleStart {
    /// The record's index.
    pub index: u64,
    /// What the caller said about the part (e.g. the scenario's name and
    /// the grade it should get), or null.
    pub note: serde_json::Value,
}

/// `vgr.CycleSummary`: a cycle's [`PartRecord`] as plain data: everything
/// in it but the typed causes, whose text the outcome and events keep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleSummary {
    /// [`CycleOutcome::label`](crate::CycleOutcome::label).
    pub outcome: String,
    /// The outcome's text, causes included.
    pub outcome_text: String,
    /// The grade.
    pub grade: Option<Grade>,
    /// The compactness.
    pub compactness: Option<f64>,
    /// Search poses visited.
    pub search_poses: usize,
    /// The positioning run.
    pub positioning: Option<vgr_servo::RunTrace>,
    /// The measurements at the grasp height.
    pub measurement: Option<PartMeasurement>,
    /// The last plan's best grasp.
    pub planned: Option<Grasp>,
    /// Every grasp attempt.
    pub attempts: Vec<GraspAttempt>,
    /// The events, as text.
    pub events: Vec<String>,
    /// Where the part went.
    pub fate: PartFate,
    /// The state the cell was left in.
    pub safe: SafeState,
    /// The cycle time, s.
    pub time_s: Option<f64>,
}

impl CycleSummary {
    /// The summary of `record`.
    pub fn of(record: &PartRecord) -> Self {
        Self {
            outcome: record.outcome.label(),
            outcome_text: record.outcome.to_string(),
            grade: record.grade,
            compactness: record.compactness,
            search_poses: record.search_poses,
            positioning: record.positioning.clone(),
            measurement: record.measurement,
            planned: record.plan.as_ref().and_then(|p| p.best),
            attempts: record.attempts.clone(),
            events: record.events.iter().map(|e| format!("{e:?}")).collect(),
            fate: record.fate,
            safe: record.safe,
            time_s: record.time_s,
        }
    }
}

/// Writes the cell's channels into a [`Recorder`] the cell's devices also
/// write to. Pass it as the cycle's observer (alone, or paired with
/// another: `(&mut frames, &mut recorder)`), and call
/// [`CellRecorder::finish_cycle`] with each record.
#[derive(Debug)]
pub struct CellRecorder {
    recorder: Recorder,
    note: serde_json::Value,
    /// The eye frame's timestamp of the cycle's last plan, ns.
    plan_frame_ns: Option<u64>,
    /// The first error met while observing (an observer cannot return it).
    error: Option<RecordError>,
}

impl CellRecorder {
    /// A cell recorder writing into `recorder`.
    pub fn new(recorder: &Recorder) -> Self {
        Self {
            recorder: recorder.clone(),
            note: serde_json::Value::Null,
            plan_frame_ns: None,
            error: None,
        }
    }

    /// Writes the configuration and the models, once before the first cycle.
    pub fn write_setup(
        &self,
        config: &CellConfig,
        models: &CalibrationModels,
    ) -> Result<(), RecordError> {
        self.recorder.write_json(
            topics::CONFIG,
            "vgr.CellConfig",
            &schemas::vgr("vgr.CellConfig"),
            config,
        )?;
        self.recorder.write_json(
            topics::CALIBRATION,
            "vgr.CalibrationModels",
            &schemas::vgr("vgr.CalibrationModels"),
            models,
        )?;
        Ok(())
    }

    /// A note the next cycle's start carries (e.g. `{"name": …,
    /// "expected": "accept"}`).
    pub fn note_next_cycle(&mut self, note: serde_json::Value) {
        self.note = note;
    }

    /// Writes the cycle's summary and its plan's annotations. Errors: this
    /// write's, or the first one met while observing the cycle.
    pub fn finish_cycle(&mut self, record: &PartRecord) -> Result<(), RecordError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.recorder.write_json(
            topics::RECORD,
            "vgr.CycleSummary",
            &schemas::vgr("vgr.CycleSummary"),
            &CycleSummary::of(record),
        )?;
        if let Some(stamp) = self.plan_frame_ns.take() {
            self.recorder.write_json(
                topics::ANNOTATIONS,
                "foxglove.ImageAnnotations",
                &schemas::image_annotations(),
                &annotations(record, stamp),
            )?;
        }
        Ok(())
    }
}

impl CycleObserver for CellRecorder {
    fn cycle_started(&mut self, index: usize) {
        self.plan_frame_ns = None;
        let start = CycleStart {
            index: index as u64,
            note: std::mem::take(&mut self.note),
        };
        if let Err(e) = self.recorder.write_json(
            topics::CYCLE,
            "vgr.CycleStart",
            &schemas::vgr("vgr.CycleStart"),
            &start,
        ) {
            self.error.get_or_insert(e);
        }
    }

    fn frame(&mut self, kind: FrameKind<'_>, _: &image::GrayImage) {
        // The plan's eye frame is the eye camera's last capture.
        if matches!(kind, FrameKind::GraspPlanned) {
            self.plan_frame_ns = self.recorder.last_frame_time_ns(CameraRole::Eye);
        }
    }
}

/// The plan of `record` as Foxglove image annotations at `stamp`: the best
/// grasp's contacts (green) and finger footprints (orange), each attempt's
/// contacts (blue).
fn annotations(record: &PartRecord, stamp: u64) -> serde_json::Value {
    let time = foxglove_time(stamp);
    let color = |r: f64, g: f64, b: f64| serde_json::json!({ "r": r, "g": g, "b": b, "a": 1.0 });
    let circle = |(x, y): (f64, f64), c: &serde_json::Value| {
        serde_json::json!({
            "timestamp": time, "position": { "x": x, "y": y }, "diameter": 8.0,
            "thickness": 2.0, "fill_color": { "r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0 },
            "outline_color": c,
        })
    };
    let mut circles = Vec::new();
    let mut points = Vec::new();
    let best = record.plan.as_ref().and_then(|p| p.best);
    if let Some(grasp) = best {
        let green = color(0.1, 0.9, 0.2);
        circles.push(circle(grasp.p1, &green));
        circles.push(circle(grasp.p2, &green));
        if let Some(gripper) = &record.gripper_px {
            for finger in grasp.finger_footprints(gripper) {
                points.push(serde_json::json!({
                    "timestamp": time, "type": 2,
                    "points": finger.iter().map(|&(x, y)| serde_json::json!({ "x": x, "y": y })).collect::<Vec<_>>(),
                    "outline_color": color(1.0, 0.6, 0.0), "outline_colors": [],
                    "fill_color": { "r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0 }, "thickness": 2.0,
                }));
            }
        }
    }
    let blue = color(0.2, 0.5, 1.0);
    for attempt in &record.attempts {
        circles.push(circle(attempt.contacts[0], &blue));
        circles.push(circle(attempt.contacts[1], &blue));
    }
    serde_json::json!({ "circles": circles, "points": points, "texts": [] })
}

/// One replayed cycle.
#[derive(Debug, Clone)]
pub struct ReplayedCycle {
    /// The recorded cycle start (index and note).
    pub start: CycleStart,
    /// The record the cell produced now.
    pub record: PartRecord,
    /// Its summary equals the recorded one.
    pub identical: bool,
    /// Where it first differs from the recorded summary: the field's path,
    /// the recorded value and the value now (`None` when identical).
    pub difference: Option<String>,
}

/// What a replay found.
#[derive(Debug, Clone)]
pub struct ReplayReport {
    /// Every recorded cycle, replayed.
    pub cycles: Vec<ReplayedCycle>,
    /// The first device call that left the recorded path.
    pub divergence: Option<Divergence>,
    /// Recorded calls no cycle consumed, per device (eye, side, arm, gripper).
    pub unreplayed: [usize; 4],
}

impl ReplayReport {
    /// Every cycle identical, no divergence, every recorded call replayed.
    pub fn identical(&self) -> bool {
        self.divergence.is_none()
            && self.unreplayed == [0; 4]
            && self.cycles.iter().all(|c| c.identical)
    }

    /// The first cycle whose summary differs, from 0.
    pub fn first_differing_cycle(&self) -> Option<usize> {
        self.cycles.iter().position(|c| !c.identical)
    }
}

/// Re-runs a recorded run: a [`SortingCell`] on the recording's replayed
/// devices, with its clock, its models and `config` (the recorded
/// configuration when `None`), one cycle per recorded cycle start.
///
/// Errors: a recording without its configuration or models, or with
/// messages on the cell's topics that do not decode; an invalid `config`.
pub fn replay(log: &ReplayLog, config: Option<CellConfig>) -> Result<ReplayReport, Error> {
    let recorded_config: CellConfig = single(log, topics::CONFIG)?;
    let models: CalibrationModels = single(log, topics::CALIBRATION)?;
    let starts: Vec<CycleStart> = all(log, topics::CYCLE)?;
    let summaries: Vec<CycleSummary> = all(log, topics::RECORD)?;
    let devices = log.devices(Tolerance::default());
    let clock = devices.clock();
    let probe = devices.probe();
    let cell_devices = Devices::new(devices.eye, devices.side, devices.arm, devices.gripper);
    let mut cell = SortingCell::new(
        config.unwrap_or(recorded_config),
        cell_devices,
        models.calibration(),
    )?
    .with_clock(clock);
    let marks = log.messages(topics::CYCLE);
    let mut cycles = Vec::with_capacity(starts.len());
    for (k, start) in starts.into_iter().enumerate() {
        // A cycle starts at its marker's time: the recording's clock may
        // have changed between cycles (cycles run on another cell).
        if let Some(mark) = marks.get(k) {
            probe.set_time_ns(mark.log_time_ns);
        }
        let record = cell.sort_one();
        let now = CycleSummary::of(&record);
        let difference = match summaries.get(k) {
            None => Some("no recorded record for this cycle".to_string()),
            Some(recorded) if *recorded == now => None,
            Some(recorded) => Some(
                first_difference(&to_value(recorded), &to_value(&now), "")
                    .unwrap_or_else(|| "the records differ".into()),
            ),
        };
        cycles.push(ReplayedCycle {
            start,
            record,
            identical: difference.is_none(),
            difference,
        });
    }
    Ok(ReplayReport {
        cycles,
        divergence: probe.divergence(),
        unreplayed: probe.remaining(),
    })
}

fn to_value(summary: &CycleSummary) -> serde_json::Value {
    serde_json::to_value(summary).unwrap_or(serde_json::Value::Null)
}

/// The path of the first value that differs between two JSON trees, with
/// both values.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x.iter().find_map(|(k, v)| match y.get(k) {
            Some(w) => first_difference(v, w, &format!("{path}.{k}")),
            None => Some(format!("{path}.{k}: recorded {v}, now missing")),
        }),
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (v, w))| first_difference(v, w, &format!("{path}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{path}: recorded {a}, now {b}")),
    }
}

fn decode<T: serde::de::DeserializeOwned>(topic: &str, data: &[u8]) -> Result<T, Error> {
    serde_json::from_slice(data).map_err(|e| Error::InvalidConfig {
        name: topic.to_string(),
        reason: format!("the recorded message does not decode: {e}"),
    })
}

fn single<T: serde::de::DeserializeOwned>(log: &ReplayLog, topic: &str) -> Result<T, Error> {
    let message = log
        .messages(topic)
        .first()
        .ok_or_else(|| Error::InvalidConfig {
            name: topic.to_string(),
            reason: "the recording has no such message".into(),
        })?;
    decode(topic, &message.data)
}

fn all<T: serde::de::DeserializeOwned>(log: &ReplayLog, topic: &str) -> Result<Vec<T>, Error> {
    log.messages(topic)
        .iter()
        .map(|m| decode(topic, &m.data))
        .collect()
}
