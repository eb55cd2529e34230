//! Issue 16: a recorded run replays identically through the same cell, a
//! changed parameter is reported at the cycle and command where the run
//! leaves the recorded path, and a recording without the cell's setup is a
//! typed error.

use std::sync::OnceLock;

use vgr::cell::recording::{CellRecorder, ReplayReport, replay, topics as cell_topics};
use vgr::cell::{CalibrationModels, CellConfig, Devices, PartRecord, SortingCell};
use vgr::drivers::record::{CameraRole, Recorded, Recorder, topics};
use vgr::drivers::replay::ReplayLog;
use vgr::scenarios::{calibration_run_on_fresh_sim, small_calibration_plan, thesis_scenarios};
use vgr::sim::{SimCell, SimConfig};

const SEED: u64 = 11;

fn models() -> CalibrationModels {
    static MODELS: OnceLock<CalibrationModels> = OnceLock::new();
    MODELS
        .get_or_init(|| {
            calibration_run_on_fresh_sim(SEED, &CellConfig::default(), &small_calibration_plan())
                .expect("calibration converges")
                .models()
        })
        .clone()
}

/// The thesis' five scenarios on one simulated cell, with `config`; the
/// run is recorded when `record` is set. Returns the records and the file.
fn run(config: &CellConfig, record: bool) -> (Vec<PartRecord>, Option<Vec<u8>>) {
    let sim = SimCell::new(SimConfig::default(), SEED).expect("default sim");
    let clock = sim.clone();
    let recorder = Recorder::in_memory()
        .expect("in memory")
        .with_clock(move || clock.time());
    let mut cell_recorder = CellRecorder::new(&recorder);
    let mut records = Vec::new();
    let clock = sim.clone();
    if record {
        cell_recorder
            .write_setup(config, &models())
            .expect("setup written");
        let devices = Devices::new(
            Recorded::camera(sim.eye_camera(), &recorder, CameraRole::Eye),
            Recorded::camera(sim.side_camera(), &recorder, CameraRole::Side),
            Recorded::device(sim.arm(), &recorder),
            Recorded::device(sim.gripper(), &recorder),
        );
        let mut cell = SortingCell::new(config.clone(), devices, models().calibration())
            .expect("valid")
            .with_clock(move || clock.time().as_secs_f64());
        for scenario in thesis_scenarios() {
            scenario.present(&sim).expect("fits");
            cell_recorder.note_next_cycle(serde_json::json!({ "name": scenario.name }));
            let record = cell.sort_one_observed(&mut cell_recorder);
            cell_recorder.finish_cycle(&record).expect("written");
            records.push(record);
        }
        let bytes = recorder.finish().expect("finished").bytes;
        (records, bytes)
    } else {
        let devices = vgr::scenarios::sim_devices(&sim);
        let mut cell = SortingCell::new(config.clone(), devices, models().calibration())
            .expect("valid")
            .with_clock(move || clock.time().as_secs_f64());
        for scenario in thesis_scenarios() {
            scenario.present(&sim).expect("fits");
            records.push(cell.sort_one());
        }
        (records, None)
    }
}

fn recorded() -> &'static (Vec<PartRecord>, Vec<u8>) {
    static RUN: OnceLock<(Vec<PartRecord>, Vec<u8>)> = OnceLock::new();
    RUN.get_or_init(|| {
        let (records, bytes) = run(&CellConfig::default(), true);
        (records, bytes.expect("recorded in memory"))
    })
}

fn replayed(config: Option<CellConfig>) -> ReplayReport {
    let log = ReplayLog::from_bytes(&recorded().1).expect("readable");
    replay(&log, config).expect("the recording has its setup")
}

#[test]
fn a_recorded_run_replays_identically() {
    let (live, bytes) = recorded();
    assert!(
        live.iter().all(|r| r.outcome.is_sorted()),
        "the thesis run sorts all five"
    );
    let report = replayed(None);
    assert!(
        report.identical(),
        "{:?} {:?}",
        report.divergence,
        report.first_differing_cycle()
    );
    assert_eq!(report.cycles.len(), 5);
    for (now, then) in report.cycles.iter().zip(live) {
        assert_eq!(now.record.outcome.label(), then.outcome.label());
        assert_eq!(now.record.attempts, then.attempts);
        assert_eq!(now.record.time_s, then.time_s);
    }
    assert_eq!(report.cycles[3].start.note["name"], "marginal oval cup");

    // The channels a viewer sees, each with its schema.
    let log = ReplayLog::from_bytes(bytes).expect("readable");
    let counts = log.call_counts();
    assert!(counts.iter().all(|&n| n > 0), "{counts:?}");
    assert_eq!(log.messages(cell_topics::RECORD).len(), 5);
    assert_eq!(log.messages(cell_topics::CYCLE).len(), 5);
    assert_eq!(log.messages(cell_topics::ANNOTATIONS).len(), 5);
    let annotations: serde_json::Value =
        serde_json::from_slice(&log.messages(cell_topics::ANNOTATIONS)[0].data).expect("JSON");
    // The best grasp's two contacts, the attempt's two, two finger footprints.
    assert_eq!(annotations["circles"].as_array().map(Vec::len), Some(4));
    assert_eq!(annotations["points"].as_array().map(Vec::len), Some(2));
    let mut schemas = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).expect("mcap") {
        let m = m.expect("message");
        let name = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        schemas.insert(m.channel.topic.clone(), name);
    }
    for (topic, schema) in [
        (topics::EYE_IMAGE, "foxglove.CompressedImage"),
        (topics::SIDE_IMAGE, "foxglove.CompressedImage"),
        (topics::ARM_TOOL, "foxglove.FrameTransform"),
        (cell_topics::ANNOTATIONS, "foxglove.ImageAnnotations"),
        (cell_topics::RECORD, "vgr.CycleSummary"),
        (cell_topics::CONFIG, "vgr.CellConfig"),
    ] {
        assert_eq!(
            schemas.get(topic).map(String::as_str),
            Some(schema),
            "{schemas:?}"
        );
    }
}

/// A stricter roundness limit makes the marginal oval cup (compactness
/// 1.01, cycle 3) a reject: its carry goes to the other bin, and that move
/// is the first divergence.
#[test]
fn a_changed_classifier_diverges_at_the_oval_cups_carry() {
    let mut config = CellConfig::default();
    config.classifier.max_compactness = 1.005;
    let report = replayed(Some(config.clone()));
    assert!(!report.identical());
    let d = report.divergence.expect("a divergence");
    assert_eq!(d.cycle, Some(3), "{d}");
    assert_eq!(d.device, "arm");
    let [accept, reject] = [config.bins.accept, config.bins.reject];
    let carry = config.motion.carry_z_mm;
    assert!(
        d.recorded.starts_with(&format!(
            "move_to({}, {}, {carry}",
            accept.x_mm, accept.y_mm
        )),
        "{d}"
    );
    assert!(
        d.now.starts_with(&format!(
            "move_to({}, {}, {carry}",
            reject.x_mm, reject.y_mm
        )),
        "{d}"
    );
    // The cycles before it replay identically.
    assert!(report.cycles[..3].iter().all(|c| c.identical));
}

/// A planner weight changed: the replay's first divergence is in the first
/// cycle whose grasp the live run with that weight executes differently.
#[test]
fn a_changed_planner_weight_diverges_where_the_live_run_does() {
    let mut config = CellConfig::default();
    config.planner.curvature_weight = 0.2;
    config.planner.center_weight = 1.0;
    let (live, _) = run(&config, false);
    let (recorded_records, _) = recorded();
    let first_changed = live
        .iter()
        .zip(recorded_records)
        .position(|(now, then)| {
            now.attempts.first().map(|a| a.pose) != then.attempts.first().map(|a| a.pose)
        })
        .expect("the weights change some grasp");
    let report = replayed(Some(config));
    let d = report.divergence.expect("a divergence");
    assert_eq!(d.cycle, Some(first_changed as u64), "{d}");
    assert_eq!(d.device, "arm");
    assert!(
        d.recorded.starts_with("move_to(") && d.now.starts_with("move_to("),
        "{d}"
    );
    assert!(report.cycles[..first_changed].iter().all(|c| c.identical));
}

#[test]
fn a_recording_without_the_cells_setup_is_a_typed_error() {
    let recorder = Recorder::in_memory().expect("in memory");
    let sim = SimCell::new(SimConfig::default(), SEED).expect("default sim");
    let mut arm = Recorded::device(sim.arm(), &recorder);
    vgr::hal::Arm::pose(&mut arm).expect("the arm answers");
    let bytes = recorder
        .finish()
        .expect("finished")
        .bytes
        .expect("in memory");
    let log = ReplayLog::from_bytes(&bytes).expect("readable");
    let err = replay(&log, None).expect_err("no configuration recorded");
    assert!(err.to_string().contains(cell_topics::CONFIG), "{err}");
}
