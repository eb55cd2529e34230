//! The sorting cell end to end on the simulated cell: the five thesis
//! scenarios against the simulator's ground truth, and fault runs that must
//! end in the right typed outcome with the cell left safe.

use std::sync::OnceLock;

use vgr::cell::positioning::{Positioner, VisionEstimator};
use vgr::cell::{
    Calibration, CellConfig, CycleOutcome, Device, Devices, Event, Grade, GripResult, PartFate,
    PartRecord, SequenceFrames, SortingCell, Stage, measure_grasp_correction,
};
use vgr::hal::ErrorKind;
use vgr::scenarios::{
    Scenario, approach_move, calibrate_on_fresh_sim, sim_devices, small_calibration_plan,
    thesis_scenarios,
};
use vgr::sim::{
    Faults, LibraryPart, Nudge, PartLocation, PartPose, SimArm, SimCamera, SimCell, SimConfig,
    SimGripper,
};

const SEED: u64 = 11;

/// One calibration for every test: fitted once on its own simulated cell
/// (same configuration as the test cells) with a small plan, to keep the
/// debug-mode run short.
fn calibrations() -> Calibration {
    static CALIBRATIONS: OnceLock<Calibration> = OnceLock::new();
    CALIBRATIONS
        .get_or_init(|| {
            calibrate_on_fresh_sim(SEED, &CellConfig::default(), &small_calibration_plan())
                .expect("calibration converges")
        })
        .clone()
}

fn cell_on(sim: &SimCell) -> SortingCell<'static, SimCamera, SimCamera, SimArm, SimGripper> {
    let clock = sim.clone();
    SortingCell::new(CellConfig::default(), sim_devices(sim), calibrations())
        .expect("default config is valid")
        .with_clock(move || clock.time().as_secs_f64())
}

/// Runs one scenario on a fresh simulated cell.
fn run(scenario: &Scenario) -> (SimCell, PartRecord) {
    let sim = SimCell::new(SimConfig::default(), SEED).expect("default sim");
    scenario.present(&sim).expect("scenario fits the table");
    let mut cell = cell_on(&sim);
    let record = cell.sort_one();
    (sim, record)
}

/// Every cycle, however it ended: gripper open, nothing held, arm answering
/// from inside the envelope at home.
fn assert_safe(sim: &SimCell, record: &PartRecord) {
    let config = CellConfig::default();
    assert!(
        record.safe.is_safe(),
        "{:?} left {:?}",
        record.outcome,
        record.safe
    );
    assert!(
        sim.held_part().is_none(),
        "still holding after {:?}",
        record.outcome
    );
    let pose = sim.encoder_pose();
    assert!(config.envelope.contains(&pose), "{pose:?}");
    assert_eq!(record.safe.arm_pose, Some(config.motion.home));
    assert!(record.safe.at_home);
    assert_eq!(sim.gripper_opening(), sim.config().gripper.max_opening);
}

/// The timed-out eye captures of a record, by stage.
fn eye_drops(record: &PartRecord) -> Vec<Stage> {
    record
        .events
        .iter()
        .filter_map(|e| match e {
            Event::FrameDropped {
                device: Device::EyeCamera,
                stage,
            } => Some(*stage),
            _ => None,
        })
        .collect()
}

#[test]
fn the_thesis_scenarios_are_sorted_as_the_thesis_sorted_them() {
    let sim = SimCell::new(SimConfig::default(), SEED).expect("default sim");
    let mut cell = cell_on(&sim);
    for scenario in thesis_scenarios() {
        let id = scenario.present(&sim).expect("scenario fits the table");
        let mut frames = SequenceFrames::new();
        let record = cell.sort_one_observed(&mut frames);
        let expected = scenario.expected();
        assert_eq!(
            record.outcome.grade(),
            Some(expected),
            "{}: {} (compactness {:?})",
            scenario.name,
            record.outcome,
            record.compactness
        );
        assert_eq!(record.grade, Some(expected), "{}", scenario.name);
        assert_eq!(record.fate, PartFate::Placed { bin: expected });
        // Ground truth: the part really is in the bin the grade names.
        let bin = match expected {
            Grade::Accept => "accept",
            Grade::Reject => "reject",
        };
        let state = sim.part(id).expect("placed");
        assert_eq!(
            state.location,
            PartLocation::Bin(bin.into()),
            "{}",
            scenario.name
        );
        // The grasp held on an attempt the record shows, with a force-closure
        // contact width the part really has.
        let attempt = record.successful_attempt().expect("a grasp held");
        let GripResult::Holding { width_mm } = attempt.result else {
            unreachable!("successful_attempt holds");
        };
        assert!(
            (attempt.pose.width_mm - width_mm).abs() < 6.0,
            "{}: planned {:.1}, held {width_mm:.1}",
            scenario.name,
            attempt.pose.width_mm
        );
        assert!(attempt.cost <= CellConfig::default().planner.accept_cost);
        // Positioning converged within the thesis' ±5 px and was recorded.
        let trace = record.positioning.as_ref().expect("positioning recorded");
        assert!(matches!(
            trace.outcome,
            Some(vgr::servo::PositioningOutcome::Converged { .. })
        ));
        let obs = record.measurement.expect("measured at the grasp height");
        assert!((obs.w_px - 155.0).abs() <= 5.0, "w = {}", obs.w_px);
        // The measured top face is the part's real height, within the side
        // camera's few millimetres.
        let height = scenario.part.part().height();
        assert!(
            (obs.part_top_mm - height).abs() < 6.0,
            "{}: top {:.1} vs {height}",
            scenario.name,
            obs.part_top_mm
        );
        assert!(record.time_s.is_some_and(|t| t > 0.0));
        assert!(record.plan.as_ref().is_some_and(|p| !p.samples.is_empty()));
        // The observer was handed the frames: the found one, positioning, the plan.
        assert!(frames.servo.len() >= 2 && frames.grasp.is_some() && frames.side.is_some());
        assert_safe(&sim, &record);
    }
}

#[test]
fn a_dropped_frame_is_retried_and_recorded() {
    let mut scenario = thesis_scenarios().remove(0);
    // Capture 1 is the first look at home, 2 the first positioning frame.
    scenario.faults = Faults {
        eye: vgr::sim::CameraFaults {
            dropped: vec![1, 3],
            ..Default::default()
        },
        ..Default::default()
    };
    let (sim, record) = run(&scenario);
    assert_eq!(record.outcome.grade(), Some(Grade::Accept));
    assert_eq!(eye_drops(&record), vec![Stage::Search, Stage::Positioning]);
    assert_safe(&sim, &record);
}

#[test]
fn a_camera_that_keeps_timing_out_is_a_typed_fault() {
    let mut scenario = thesis_scenarios().remove(0);
    scenario.faults.eye.dropped = vec![1, 2, 3];
    let (sim, record) = run(&scenario);
    assert!(
        matches!(
            record.outcome,
            CycleOutcome::HardwareFault {
                stage: Stage::Search,
                ..
            }
        ),
        "{:?}",
        record.outcome
    );
    assert_eq!(
        record.outcome.hardware(),
        Some((Device::EyeCamera, ErrorKind::Timeout))
    );
    assert_eq!(eye_drops(&record), vec![Stage::Search; 3]);
    assert_safe(&sim, &record);
}

/// Issue 14, D5: three timeouts in a row (with two retries) were 2 dropped
/// frames during the search and 3 during positioning. Every timed-out
/// capture is one dropped frame, wherever it happens.
#[test]
fn three_timeouts_in_a_row_are_three_dropped_frames_in_any_stage() {
    // Capture 1 is the look at home; 2–4 are positioning's first frame and
    // its two retries.
    for (dropped, stage) in [
        (vec![1, 2, 3], Stage::Search),
        (vec![2, 3, 4], Stage::Positioning),
    ] {
        let mut scenario = thesis_scenarios().remove(0);
        scenario.faults.eye.dropped = dropped;
        let (sim, record) = run(&scenario);
        assert!(
            matches!(record.outcome, CycleOutcome::HardwareFault { stage: s, .. } if s == stage),
            "{:?}",
            record.outcome
        );
        assert_eq!(
            record.outcome.hardware(),
            Some((Device::EyeCamera, ErrorKind::Timeout))
        );
        assert_eq!(eye_drops(&record), vec![stage; 3]);
        assert_safe(&sim, &record);
    }
}

#[test]
fn a_part_that_vanishes_during_positioning_is_lost() {
    let mut scenario = thesis_scenarios().remove(0);
    scenario.faults.vanish_at_eye_capture = Some(2);
    let (sim, record) = run(&scenario);
    assert!(
        matches!(
            record.outcome,
            CycleOutcome::PartLost {
                stage: Stage::Positioning
            }
        ),
        "{:?}",
        record.outcome
    );
    assert!(
        record.positioning.is_some(),
        "the positioning trace is kept"
    );
    assert!(record.attempts.is_empty() && record.grade.is_none());
    assert_safe(&sim, &record);
}

#[test]
fn an_arm_fault_during_positioning_ends_the_cycle_safely() {
    let mut scenario = thesis_scenarios().remove(0);
    // Move 1 goes home; move 2 is the computed-kinematics move.
    scenario.faults.arm_fault_at_move = Some(2);
    let (sim, record) = run(&scenario);
    assert!(
        matches!(
            record.outcome,
            CycleOutcome::HardwareFault {
                stage: Stage::Positioning,
                ..
            }
        ),
        "{:?}",
        record.outcome
    );
    assert_eq!(
        record.outcome.hardware(),
        Some((Device::Arm, ErrorKind::Fault))
    );
    // The iterations up to the fault are kept: the first measurement and
    // the computed move it commanded, which faulted.
    let trace = record
        .positioning
        .as_ref()
        .expect("the interrupted run's trace is kept");
    assert!(trace.outcome.is_none(), "{:?}", trace.outcome);
    assert_eq!(trace.records.len(), 1);
    assert!(trace.records[0].commanded.is_some());
    assert_safe(&sim, &record);
}

#[test]
fn an_arm_fault_while_placing_opens_the_gripper_and_goes_home() {
    let scenario = thesis_scenarios().remove(4);
    let (dry, dry_record) = run(&scenario);
    assert!(dry_record.outcome.is_sorted());
    // A sorted cycle ends "release height, open, lift from the bin", then the
    // safe state's move home: the release move is the third last.
    let mut faulty = scenario.clone();
    faulty.faults.arm_fault_at_move = Some(dry.moves() - 2);
    let (sim, record) = run(&faulty);
    assert!(
        matches!(
            record.outcome,
            CycleOutcome::HardwareFault {
                stage: Stage::Placing,
                ..
            }
        ),
        "{:?}",
        record.outcome
    );
    assert_eq!(
        record.outcome.hardware(),
        Some((Device::Arm, ErrorKind::Fault))
    );
    assert!(
        record.successful_attempt().is_some(),
        "it was holding the part"
    );
    // Issue 14, D4: the recovery let go of the part over the reject bin, and
    // the record says so, as the simulator's world does.
    let id = sim.parts()[0].id;
    assert_eq!(
        sim.part(id).expect("placed").location,
        PartLocation::Bin("reject".into())
    );
    assert!(
        matches!(
            record.fate,
            PartFate::DroppedInBin {
                bin: Grade::Reject,
                ..
            }
        ),
        "{:?}",
        record.fate
    );
    assert_eq!(record.fate.bin(), Some(Grade::Reject));
    assert_safe(&sim, &record);
}

/// Issue 14, D8: a transient fault on the recovery's move home left the
/// arm away from home. Each recovery move is now tried twice.
#[test]
fn a_transient_fault_on_the_way_home_is_retried() {
    let scenario = thesis_scenarios().remove(0);
    let (dry, dry_record) = run(&scenario);
    assert!(dry_record.outcome.is_sorted());
    // The last move of a sorted cycle is the recovery's move home.
    let mut faulty = scenario.clone();
    faulty.faults.arm_fault_at_move = Some(dry.moves());
    let (sim, record) = run(&faulty);
    assert!(record.outcome.is_sorted(), "{:?}", record.outcome);
    let problems = record
        .events
        .iter()
        .filter(|e| matches!(e, Event::RecoveryProblem { .. }))
        .count();
    assert_eq!(problems, 1, "{:?}", record.events);
    assert_eq!(sim.moves(), dry.moves() + 1, "the home move was sent again");
    assert_safe(&sim, &record);
}

#[test]
fn a_failed_first_grasp_is_retried_with_a_fresh_look() {
    let scenario = thesis_scenarios().remove(0);
    let (_, dry) = run(&scenario);
    // The move after which the part is pushed: the approach over the first
    // grasp (home, the positioning moves, then the approach).
    let approach =
        1 + dry.search_poses as u64 + dry.positioning_iterations().expect("positioned") as u64 + 1;
    assert_eq!(approach_move(&dry), Some(approach));
    let mut nudged = scenario.clone();
    nudged.faults.nudge = Some(Nudge {
        at_move: approach,
        dx: 22.0,
        dy: -18.0,
        dtheta: 0.0,
    });
    let (sim, record) = run(&nudged);
    assert_eq!(
        record.outcome.grade(),
        Some(Grade::Accept),
        "{:?}",
        record.events
    );
    assert_eq!(record.attempts.len(), 2);
    assert_eq!(record.attempts[0].result, GripResult::Empty);
    assert!(matches!(
        record.attempts[1].result,
        GripResult::Holding { .. }
    ));
    assert!(
        record
            .events
            .iter()
            .any(|e| matches!(e, Event::GraspEmpty { attempt: 1 }))
    );
    // Both plans are kept: the first, superseded by the fresh look, too.
    assert_eq!(record.earlier_plans.len(), 1);
    assert!(record.plan.is_some());
    // The retry went where the part was pushed to.
    let shift = (
        record.attempts[1].pose.center[0] - record.attempts[0].pose.center[0],
        record.attempts[1].pose.center[1] - record.attempts[0].pose.center[1],
    );
    assert!(
        (shift.0 - 22.0).abs() < 8.0 && (shift.1 + 18.0).abs() < 8.0,
        "{shift:?}"
    );
    assert_safe(&sim, &record);
}

#[test]
fn an_empty_table_is_searched_then_reported_as_no_part() {
    let sim = SimCell::new(SimConfig::default(), SEED).expect("default sim");
    let mut cell = cell_on(&sim);
    let record = cell.sort_one();
    let rings = CellConfig::default().search.rings as usize;
    assert!(
        matches!(
            record.outcome,
            CycleOutcome::NoPart { poses_searched } if poses_searched == 4 * rings * (rings + 1)
        ),
        "{:?}",
        record.outcome
    );
    assert_safe(&sim, &record);
}

/// Issue 14, D6: with 100,000 search rings an empty table kept the cycle
/// running. Rings are bounded, and at the bound the walk ends where the
/// envelope does.
#[test]
fn an_empty_table_searched_at_the_ring_bound_still_ends() {
    let sim = SimCell::new(SimConfig::default(), SEED).expect("default sim");
    let mut config = CellConfig::default();
    config.search.rings = vgr::cell::MAX_SEARCH_RINGS;
    let reachable =
        vgr::cell::search_poses(&config.motion.home, &config.search, &config.envelope).len();
    let mut cell = SortingCell::new(config, sim_devices(&sim), calibrations()).expect("valid");
    let record = cell.sort_one();
    assert!(
        matches!(record.outcome, CycleOutcome::NoPart { poses_searched } if poses_searched == reachable),
        "{:?} (reachable {reachable})",
        record.outcome
    );
    assert_safe(&sim, &record);
}

#[test]
fn a_part_out_of_view_is_found_by_the_search_pattern() {
    let scenario = Scenario::new(
        "far good cup",
        LibraryPart::GoodCup,
        PartPose::new(-125.0, 10.0, 0.0),
    );
    let (sim, record) = run(&scenario);
    assert_eq!(record.outcome.grade(), Some(Grade::Accept));
    assert!(record.search_poses > 0);
    assert!(
        record
            .events
            .iter()
            .any(|e| matches!(e, Event::FoundBySearch { .. }))
    );
    assert_safe(&sim, &record);
}

/// Servoes onto a cup at `spot` and measures the grasp correction there.
fn correction_on(config: SimConfig, spot: [f64; 2]) -> [f64; 2] {
    let sim = SimCell::new(config, SEED).expect("sim");
    sim.place_part(
        LibraryPart::GoodCup.part(),
        PartPose::new(spot[0], spot[1], 0.0),
    )
    .expect("cup fits");
    let cell = CellConfig::default();
    let mut rig = Devices::new(sim.eye_camera(), sim.side_camera(), sim.arm(), ());
    let positioner = Positioner::new(
        vgr::servo::Strategy::VisualServo,
        vgr::kinematics::ServoGeometry::default(),
        VisionEstimator {
            eye: cell.vision.target,
            side: cell.vision.side,
        },
    );
    positioner
        .run(
            &mut rig,
            &positioner.default_desired(cell.positioning.desired_w_px),
        )
        .expect("runs")
        .require_converged()
        .expect("converges");
    measure_grasp_correction(&mut rig, &cell, spot, 3).expect("measurable")
}

#[test]
fn the_grasp_correction_is_nil_on_an_ideal_cell_and_removes_the_bias_of_a_real_one() {
    // Nominal camera, exact arm: nothing to correct.
    let ideal = correction_on(SimConfig::ideal(), [40.0, 0.0]);
    assert!(ideal[0].hypot(ideal[1]) < 0.6, "{ideal:?}");

    // The default cell's perturbed mount and arm bias put grasps millimetres
    // off; with the measured correction the commanded grasp centre of a cup
    // elsewhere lands on its true centre.
    let c = correction_on(SimConfig::default(), [40.0, 0.0]);
    assert!(
        c[0].hypot(c[1]) > 1.5,
        "the default cell is perturbed: {c:?}"
    );
    let sim = SimCell::new(SimConfig::default(), SEED).expect("sim");
    let truth = PartPose::new(-15.0, 30.0, 0.0);
    Scenario::new("cup", LibraryPart::GoodCup, truth)
        .present(&sim)
        .expect("fits");
    let mut config = CellConfig::default();
    config.motion.grasp_correction_mm = c;
    let mut cell = SortingCell::new(config, sim_devices(&sim), calibrations()).expect("valid");
    let record = cell.sort_one();
    let attempt = record.attempts.first().expect("grasped");
    let (dx, dy) = (attempt.pose.pose.x - truth.x, attempt.pose.pose.y - truth.y);
    assert!(
        dx.hypot(dy) < 1.5,
        "grasp centre off by ({dx:.2}, {dy:.2}) mm"
    );
    assert!(record.outcome.is_sorted());
}
