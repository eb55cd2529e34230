//! Issue 15: clearing a table of several parts, judged against the
//! simulator's world: every part ends in a bin or is listed as left with its
//! reason, no finger meets a neighbour, and parts the side camera can see
//! clearly are sorted.

use std::sync::OnceLock;

use vgr::cell::{Calibration, CellConfig, LeftReason, TrayEnd};
use vgr::scenarios::{calibrate_on_fresh_sim, small_calibration_plan};
use vgr::sim::{LibraryPart, PartLocation, PartPose, SimCell, SimConfig, TrayConfig};
use vgr::trays::{run_tray_observed, tray_devices};

fn calibration() -> Calibration {
    static CALIBRATION: OnceLock<Calibration> = OnceLock::new();
    CALIBRATION
        .get_or_init(|| {
            calibrate_on_fresh_sim(11, &CellConfig::default(), &small_calibration_plan())
                .expect("calibration converges")
        })
        .clone()
}

/// Three cups in a row across the table (apart in y, so the side camera,
/// which looks along x, sees each one alone): all three sorted into the
/// bins their shapes call for, first try, no neighbour touched.
#[test]
fn a_row_of_cups_is_cleared_into_the_right_bins() {
    let sim = SimCell::new(SimConfig::default(), 21).expect("default sim");
    let cups = [
        (LibraryPart::GoodCup, (40.0, -85.0)),
        (LibraryPart::DentedCup, (40.0, 0.0)),
        (LibraryPart::OvalCup, (40.0, 85.0)),
    ];
    let ids: Vec<_> = cups
        .iter()
        .map(|&(part, (x, y))| {
            sim.place_part(part.part(), PartPose::new(x, y, 0.3))
                .expect("fits")
        })
        .collect();
    let clock = sim.clone();
    let mut cell =
        vgr::cell::SortingCell::new(CellConfig::default(), tray_devices(&sim), calibration())
            .expect("valid")
            .with_clock(move || clock.time().as_secs_f64());
    let record = cell.clear_table();
    assert_eq!(record.end, TrayEnd::Cleared);
    assert_eq!(
        record.sorted(),
        3,
        "{:#?}",
        record
            .cycles
            .iter()
            .map(|r| r.outcome.to_string())
            .collect::<Vec<_>>()
    );
    assert_eq!(record.sorted_first_try(), 3);
    assert!(record.left.is_empty(), "{:?}", record.left);
    for (id, (part, _)) in ids.iter().zip(cups) {
        let bin = if part.part().intact() {
            "accept"
        } else {
            "reject"
        };
        assert_eq!(
            sim.part(*id).expect("placed").location,
            PartLocation::Bin(bin.into()),
            "{part:?}"
        );
    }
    assert_eq!(cell.into_devices().gripper.neighbour_collisions, 0);
}

/// Seeded 8-part trays: whatever the cell manages, every part is in a bin
/// or listed as left with a reason, and no finger or the body ever met a
/// neighbour (from the simulator's grasp reports).
#[test]
fn every_part_of_a_tray_is_accounted_for_and_no_neighbour_is_hit() {
    let sim = SimCell::new(SimConfig::default(), 22).expect("default sim");
    for seed in 0..2 {
        let mut frames = vgr::cell::TrayFrames::new();
        let score = run_tray_observed(
            &sim,
            &TrayConfig::default(),
            seed,
            &CellConfig::default(),
            &calibration(),
            &mut frames,
        )
        .expect("the tray fits");
        // The sequence picture: the tray, then one panel per planned cycle,
        // four to a row of 640 × 480 frames shrunk by 4 (160 × 120).
        assert_eq!(frames.cycles.len(), score.record.cycles.len());
        let planned = frames.cycles.iter().filter(|(_, p)| p.is_some()).count();
        assert!(planned >= score.sorted, "seed {seed}");
        let picture = frames.sequence_image(&score.record, "TRAY", 4);
        let rows = (1 + planned as u32).div_ceil(4);
        assert_eq!(picture.width(), 4 * 160 + 5 * 4);
        assert_eq!(
            picture.height(),
            18 + 6 + rows * (120 + 18) + (rows + 1) * 4
        );
        assert_eq!(score.parts, 8);
        assert_eq!(score.neighbour_collisions, 0, "seed {seed}");
        assert_eq!(score.unaccounted, 0, "seed {seed}");
        assert!(score.sorted >= 1, "seed {seed}: something was sorted");
        let on_table = sim
            .parts()
            .iter()
            .filter(|p| !matches!(p.location, PartLocation::Bin(_)))
            .count();
        assert_eq!(on_table, score.parts - score.sorted);
        for left in &score.record.left {
            assert!(matches!(
                left.reason,
                LeftReason::Merged
                    | LeftReason::GaveUp { .. }
                    | LeftReason::OutOfCycles
                    | LeftReason::NeverWhole
            ));
        }
        // Each part still on the table is one the record lists as left:
        // there is a left entry where the part really is.
        for p in sim
            .parts()
            .iter()
            .filter(|p| p.location == PartLocation::Table)
        {
            let listed = score
                .record
                .left
                .iter()
                .any(|l| (l.at[0] - p.pose.x).hypot(l.at[1] - p.pose.y) < 45.0);
            assert!(
                listed,
                "seed {seed}: {} at ({:.0}, {:.0}) is not listed as left",
                p.part.name(),
                p.pose.x,
                p.pose.y
            );
        }
    }
}

/// A clear-table run of a hand-laid scene, with the simulator's count of
/// closes that met a neighbour.
fn clear(
    sim: &SimCell,
    config: CellConfig,
) -> (vgr::cell::TrayRecord, usize, Vec<vgr::sim::GraspReport>) {
    let clock = sim.clone();
    let mut cell = vgr::cell::SortingCell::new(config, tray_devices(sim), calibration())
        .expect("valid")
        .with_clock(move || clock.time().as_secs_f64());
    let record = cell.clear_table();
    let gripper = cell.into_devices().gripper;
    (record, gripper.neighbour_collisions, gripper.reports)
}

/// The indices of the plug and the crushed cup that touch in `tray` (tray
/// 12 has such a pair; its ground truth says so).
fn plug_against_crushed_cup(tray: &vgr::sim::Tray) -> (usize, usize) {
    tray.touching_pairs()
        .into_iter()
        .find(|&(i, j)| {
            let mut parts = [tray.parts[i].part, tray.parts[j].part];
            parts.sort_by_key(|p| p.name());
            parts == [LibraryPart::CrushedCup, LibraryPart::Plug]
        })
        .expect("tray 12 has a plug touching a crushed cup")
}

/// Touching pairs — a plug against a crushed cup (a small part against a
/// large one), two good cups side by side — are never grasped across both
/// parts: the simulator reports no close on two parts and no finger on a
/// neighbour, the two cups end in their bin, and a part of the plug's pair
/// that is not in its bin is listed as left.
#[test]
fn a_touching_pair_is_separated_and_never_grasped_across_both_parts() {
    let sim = SimCell::new(SimConfig::default(), 23).expect("default sim");
    let check = |what: &str, all_sorted: bool| {
        let (record, collisions, reports) = clear(&sim, CellConfig::default());
        assert_eq!(collisions, 0, "{what}");
        assert!(
            reports
                .iter()
                .all(|r| !matches!(r.reason, vgr::sim::GraspReason::TwoParts)),
            "{what}: {reports:?}"
        );
        for state in sim
            .parts()
            .iter()
            .filter(|p| p.location != PartLocation::Gone)
        {
            let bin = if state.part.intact() {
                "accept"
            } else {
                "reject"
            };
            let listed = record
                .left
                .iter()
                .any(|l| (l.at[0] - state.pose.x).hypot(l.at[1] - state.pose.y) < 45.0);
            if state.location == PartLocation::Table && !all_sorted {
                assert!(
                    listed,
                    "{what}: the {} is on the table but not listed",
                    state.part.name()
                );
                continue;
            }
            assert_eq!(
                state.location,
                PartLocation::Bin(bin.into()),
                "{what}: the {}: {:?}; left {:?}",
                state.part.name(),
                record
                    .cycles
                    .iter()
                    .map(|r| r.outcome.to_string())
                    .collect::<Vec<_>>(),
                record.left
            );
        }
    };
    // Tray 12's plug and crushed cup touch (its ground truth says so); the
    // rest of the tray is taken away.
    let tray = vgr::sim::lay_out_tray(&sim, &TrayConfig::default(), 12).expect("fits");
    let (i, j) = plug_against_crushed_cup(&tray);
    for (k, part) in tray.parts.iter().enumerate() {
        if k != i && k != j {
            sim.remove_part(part.id).expect("placed");
        }
    }
    // The plug lies along the crushed cup's side, where the cup's own
    // grasps close, and the cup boxes the plug in: either may be left, but
    // then listed.
    check("a plug against a crushed cup", false);
    // Two good cups (radius 35) 70.2 mm apart: a 0.2 mm gap.
    sim.clear_parts();
    for y in [-35.1, 35.1] {
        sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(60.0, y, 0.0))
            .expect("fits");
    }
    check("two good cups side by side", true);
}

/// Neighbours lower than the fingertips are passed over: a good cup ringed
/// by six plugs (14 mm tall, 11 mm off its rim, closing every direction to
/// fingers that went down to the table) is grasped first try over them, as
/// the eye camera measures their height; then the plugs are cleared too.
#[test]
fn low_neighbours_are_passed_over() {
    let sim = SimCell::new(SimConfig::default(), 24).expect("default sim");
    let (cx, cy) = (40.0, 0.0);
    let cup = sim
        .place_part(LibraryPart::GoodCup.part(), PartPose::new(cx, cy, 0.0))
        .expect("fits");
    for k in 0..6 {
        let a = f64::from(k) * std::f64::consts::FRAC_PI_3;
        // The plug's long axis tangent to the ring, its tab outwards.
        let (x, y) = (cx + 53.0 * a.cos(), cy + 53.0 * a.sin());
        sim.place_part(
            LibraryPart::Plug.part(),
            PartPose::new(x, y, a - std::f64::consts::FRAC_PI_2),
        )
        .expect("fits");
    }
    let mut config = CellConfig::default();
    // The cup first, while the plugs are all around it.
    config.tray.order = vgr::cell::PickOrder::Largest;
    let (record, collisions, _) = clear(&sim, config);
    let first = &record.cycles[0];
    assert!(first.outcome.is_sorted(), "{}", first.outcome);
    assert_eq!(first.attempts.len(), 1);
    assert_eq!(
        sim.part(cup).expect("placed").location,
        PartLocation::Bin("accept".into())
    );
    let plan = first.plan.as_ref().expect("planned");
    assert_eq!(
        plan.rejections().neighbour,
        0,
        "the plugs are below the fingers"
    );
    assert_eq!(collisions, 0);
    assert_eq!(record.sorted(), 7, "{:?}", record.left);
}

/// Touching parts in a simulated frame are separated into their own
/// areas: each piece of the pair's blob has the area the part has in the
/// same view when it lies there alone (found by the single-part target
/// finder), within 3 %. The pairs: tray 12's plug against a crushed cup,
/// and two good cups 0.2 mm apart; the camera above the pair.
#[test]
fn touching_parts_in_a_frame_are_separated_into_their_own_areas() {
    use vgr::hal::{Arm, Camera};
    let sim = SimCell::new(SimConfig::default(), 25).expect("default sim");
    let vision = CellConfig::default().vision;
    let parts_config = vgr::vision::PartsConfig {
        level: vision.target.level,
        filter: vision.target.filter,
        ..vgr::vision::PartsConfig::default()
    };
    let tray = vgr::sim::lay_out_tray(&sim, &TrayConfig::default(), 12).expect("fits");
    let (i, j) = plug_against_crushed_cup(&tray);
    let cases = [
        [
            (tray.parts[i].part, tray.parts[i].pose),
            (tray.parts[j].part, tray.parts[j].pose),
        ],
        [
            (LibraryPart::GoodCup, PartPose::new(30.0, -35.1, 0.0)),
            (LibraryPart::GoodCup, PartPose::new(30.0, 35.1, 0.0)),
        ],
    ];
    let mut arm = sim.arm();
    let mut camera = sim.eye_camera();
    for case in cases {
        let (x, y) = (
            (case[0].1.x + case[1].1.x) / 2.0,
            (case[0].1.y + case[1].1.y) / 2.0,
        );
        arm.move_to(vgr::kinematics::WorldPose::new(x, y, 200.0, 0.0))
            .expect("in reach");
        let alone: Vec<u64> = case
            .iter()
            .map(|&(part, pose)| {
                sim.clear_parts();
                sim.place_part(part.part(), pose).expect("fits");
                let frame = camera.capture().expect("frame");
                vgr::vision::find_target(&frame.image, &vision.target)
                    .expect("one part")
                    .blob
                    .area
            })
            .collect();
        sim.clear_parts();
        for &(part, pose) in &case {
            sim.place_part(part.part(), pose).expect("fits");
        }
        let frame = camera.capture().expect("frame");
        let found = vgr::vision::find_parts(&frame.image, &parts_config).expect("valid");
        assert_eq!(found.len(), 2, "{case:?}: {} parts", found.len());
        assert!(found.iter().all(|p| p.split_from == Some(2) && !p.merged));
        let mut areas: Vec<u64> = found.iter().map(|p| p.blob.area).collect();
        let mut truth = alone.clone();
        areas.sort_unstable();
        truth.sort_unstable();
        for (a, t) in areas.iter().zip(&truth) {
            let error = (*a as f64 - *t as f64).abs() / *t as f64;
            assert!(error < 0.03, "{case:?}: piece {a} px vs {t} px alone");
        }
    }
}

/// A part at the edge of the arm's reach: its best grasps would turn the
/// tool to a pose outside the envelope, so the cell takes the best one it
/// can reach instead of giving up (tray 2's badly crushed cup, alone).
#[test]
fn a_part_at_the_edge_of_reach_is_grasped_by_a_grasp_the_arm_can_reach() {
    let sim = SimCell::new(SimConfig::default(), 26).expect("default sim");
    let id = sim
        .place_part(
            LibraryPart::BadlyCrushedCup.part(),
            PartPose::new(188.0, -31.0, 2.17),
        )
        .expect("fits");
    let config = CellConfig::default();
    let (record, collisions, _) = clear(&sim, config.clone());
    assert_eq!(collisions, 0);
    let first = &record.cycles[0];
    assert!(first.outcome.is_sorted(), "{}", first.outcome);
    assert_eq!(
        sim.part(id).expect("placed").location,
        PartLocation::Bin("reject".into())
    );
    let attempt = first.attempts.last().expect("a grasp");
    assert!(config.envelope.contains(&attempt.pose.pose));
}

/// A plug, its long axis along y, boxed in by four 40 mm blocks: 38 mm off
/// its long sides and 41 mm off its ends, so a fully open finger (45..55 mm
/// out) lands on a block whichever way the jaws close, and pre-shaped ones
/// across the plug (its 7 mm half-width, 3 + 3 mm, then 10 mm deep) come
/// down in the gap.
fn boxed_plug(sim: &SimCell) -> vgr::sim::PartId {
    let plug = sim
        .place_part(
            LibraryPart::Plug.part(),
            PartPose::new(40.0, 0.0, std::f64::consts::FRAC_PI_2),
        )
        .expect("fits");
    for (x, y) in [(-18.0, 0.0), (98.0, 0.0), (40.0, 65.0), (40.0, -65.0)] {
        sim.place_part(LibraryPart::SquareBlock.part(), PartPose::new(x, y, 0.0))
            .expect("fits");
    }
    plug
}

#[test]
fn a_part_no_open_jaws_reach_is_grasped_with_the_jaws_pre_shaped() {
    let mut config = CellConfig::default();
    config.tray.order = vgr::cell::PickOrder::Nearest;
    config.tray.max_cycles = 1;
    // The jaws fully open only: no grasp is clear of the blocks.
    let sim = SimCell::new(SimConfig::default(), 26).expect("default sim");
    boxed_plug(&sim);
    let open_only = CellConfig {
        gripper: vgr::cell::GripperConfig {
            pre_shape: false,
            ..config.gripper
        },
        ..config.clone()
    };
    let (record, _, grasps) = clear(&sim, open_only);
    let first = &record.cycles[0];
    assert_eq!(first.outcome.label(), "no-grasp", "{}", first.outcome);
    assert!(grasps.is_empty());
    // Pre-shaped: sorted at the first try, the fingers clear of every block
    // by the simulator's geometry.
    let sim = SimCell::new(SimConfig::default(), 26).expect("default sim");
    let plug = boxed_plug(&sim);
    let (record, collisions, grasps) = clear(&sim, config.clone());
    let first = &record.cycles[0];
    assert!(first.outcome.is_sorted(), "{}", first.outcome);
    assert_eq!(first.attempts.len(), 1);
    let opening = first.attempts[0].pose.opening_mm.expect("pre-shaped");
    let width = first.attempts[0].pose.width_mm;
    // The grasp's width, 3 mm each side for the planner's margin and 3 more
    // for the approach: far narrower than the 90 mm open jaws.
    assert!(
        (opening - (width + 12.0)).abs() < 1.0,
        "{opening} for {width}"
    );
    assert_eq!(grasps[0].reason, vgr::sim::GraspReason::Held);
    assert_eq!(collisions, 0);
    assert_eq!(
        sim.part(plug).expect("placed").location,
        PartLocation::Bin("reject".into())
    );
}

/// The simulated jaws without `open_to`: they cannot pre-shape.
struct OpenCloseOnly(vgr::sim::SimGripper);

impl vgr::hal::ErrorType for OpenCloseOnly {
    type Error = vgr::sim::SimError;
}

impl vgr::hal::Gripper for OpenCloseOnly {
    fn open(&mut self) -> Result<(), Self::Error> {
        self.0.open()
    }
    fn close(&mut self) -> Result<vgr::hal::GripOutcome, Self::Error> {
        self.0.close()
    }
}

#[test]
fn a_gripper_that_cannot_pre_shape_never_comes_down_wide_open_on_a_boxed_in_part() {
    let sim = SimCell::new(SimConfig::default(), 26).expect("default sim");
    let plug = boxed_plug(&sim);
    let mut config = CellConfig::default();
    config.tray.order = vgr::cell::PickOrder::Nearest;
    config.tray.max_cycles = 1;
    let devices = vgr::cell::Devices::new(
        sim.eye_camera(),
        sim.side_camera(),
        sim.arm(),
        OpenCloseOnly(sim.gripper()),
    );
    let mut cell = vgr::cell::SortingCell::new(config, devices, calibration()).expect("valid");
    let record = cell.clear_table();
    let first = &record.cycles[0];
    match first.outcome {
        vgr::cell::CycleOutcome::CannotPreshape {
            asked_mm,
            opened_mm,
        } => {
            assert!(asked_mm < 40.0, "{asked_mm}");
            assert_eq!(opened_mm, None);
        }
        ref other => panic!("{other}"),
    }
    // The jaws never closed: nothing came down on the blocks.
    assert!(first.attempts.is_empty());
    assert!(sim.last_grasp().is_none());
    assert_eq!(
        sim.part(plug).expect("placed").location,
        PartLocation::Table
    );
    assert!(first.safe.is_safe());
}

/// Tray 10 of the 20-tray benchmark (`lay_out_tray` seed 17): a dented cup
/// touches two oval cups, and each of those a crushed cup. Where the vision
/// sees a part alone only once it is split off its neighbours, the part is
/// set apart on a free spot (nothing within `SPOT_CLEARANCE_MM` of it, by the
/// simulator's world), and graded and sorted into its class's bin once seen
/// whole.
#[test]
fn a_part_seen_only_split_off_its_neighbours_is_set_apart_then_sorted_whole() {
    let sim = SimCell::new(SimConfig::default(), 27).expect("default sim");
    let tray = vgr::sim::lay_out_tray(&sim, &TrayConfig::default(), 17).expect("fits");
    let (record, table, collisions, grasps) = clear_watching_the_table(&sim);
    assert_eq!(collisions, 0);
    let mut closes = 0;
    let mut set_apart = 0;
    for (cycle, table) in record.cycles.iter().zip(&table) {
        closes += cycle.attempts.len();
        let vgr::cell::CycleOutcome::SetApart { at } = cycle.outcome else {
            continue;
        };
        set_apart += 1;
        assert!(cycle.grade.is_none(), "graded on a split outline");
        let id = grasps[closes - 1].part.expect("held a part");
        // Where it was set down, no part on the table lay near.
        for p in table.iter().filter(|p| p.id != id) {
            let d = (p.pose.x - at[0]).hypot(p.pose.y - at[1]);
            assert!(
                d >= 90.0,
                "set down {d:.0} mm from the {} at {at:?}",
                p.part.name()
            );
        }
        let part = sim.part(id).expect("placed");
        let bin = if part.part.class() == vgr::sim::PartClass::IntactCup {
            "accept"
        } else {
            "reject"
        };
        assert_eq!(
            part.location,
            PartLocation::Bin(bin.into()),
            "{}",
            part.part.name()
        );
    }
    assert!(
        set_apart > 0,
        "no part was set apart: {:?}",
        record
            .cycles
            .iter()
            .map(|c| c.outcome.label())
            .collect::<Vec<_>>()
    );
    for p in &tray.parts {
        let s = sim.part(p.id).expect("placed");
        if let PartLocation::Bin(bin) = &s.location {
            let accept = s.part.class() == vgr::sim::PartClass::IntactCup;
            assert_eq!(bin == "accept", accept, "{} in {bin}", s.part.name());
        }
    }
}

/// The parts on the table as each cycle starts, from the simulator.
struct TableAtStart {
    sim: SimCell,
    cycles: Vec<Vec<vgr::sim::PartState>>,
}

impl vgr::cell::CycleObserver for TableAtStart {
    fn cycle_started(&mut self, _: usize) {
        self.cycles.push(self.sim.parts_on_table());
    }
    fn frame(&mut self, _: vgr::cell::FrameKind<'_>, _: &image::GrayImage) {}
}

/// [`clear`] with the default configuration, and the simulator's table at
/// the start of each cycle.
fn clear_watching_the_table(
    sim: &SimCell,
) -> (
    vgr::cell::TrayRecord,
    Vec<Vec<vgr::sim::PartState>>,
    usize,
    Vec<vgr::sim::GraspReport>,
) {
    let clock = sim.clone();
    let mut cell =
        vgr::cell::SortingCell::new(CellConfig::default(), tray_devices(sim), calibration())
            .expect("valid")
            .with_clock(move || clock.time().as_secs_f64());
    let mut table = TableAtStart {
        sim: sim.clone(),
        cycles: Vec::new(),
    };
    let record = cell.clear_table_observed(&mut table);
    let gripper = cell.into_devices().gripper;
    (
        record,
        table.cycles,
        gripper.neighbour_collisions,
        gripper.reports,
    )
}

/// The parts of `table` (the simulator's, as the cycle started) whose tops
/// `cycle` measured ([`vgr::cell::Event::TopMeasured`]), by name; asserts
/// each measured top lies within 5 mm of the height of the part nearest
/// where it was measured.
fn tops_measured(cycle: &vgr::cell::PartRecord, table: &[vgr::sim::PartState]) -> Vec<String> {
    let mut names = Vec::new();
    for event in &cycle.events {
        let vgr::cell::Event::TopMeasured {
            at,
            top_mm: Some(top),
        } = event
        else {
            continue;
        };
        let nearest = table
            .iter()
            .min_by(|a, b| {
                let d = |p: &vgr::sim::PartState| (p.pose.x - at[0]).hypot(p.pose.y - at[1]);
                d(a).total_cmp(&d(b))
            })
            .expect("a part on the table");
        let height = nearest.part.height();
        assert!(
            (top - height).abs() < 5.0,
            "measured {top:.1} mm for the {} ({height} mm) at {at:?}",
            nearest.part.name()
        );
        names.push(nearest.part.name().to_string());
    }
    names
}

/// Tray 6 of the 20-tray benchmark (`lay_out_tray` seed 13). The gripper's
/// body reaches past the frame a grasp is planned on, so the tops of the
/// parts the survey saw out of that frame, where the body could meet them,
/// are measured from straight above: each within 5 mm of the simulator's
/// height for the part there, tall cups and a low plug alike; and no
/// finger or body meets a neighbour.
#[test]
fn the_tops_of_parts_out_of_the_planning_frame_are_measured_before_a_grasp_near_them() {
    let sim = SimCell::new(SimConfig::default(), 28).expect("default sim");
    vgr::sim::lay_out_tray(&sim, &TrayConfig::default(), 13).expect("fits");
    let (record, table, collisions, _) = clear_watching_the_table(&sim);
    assert_eq!(collisions, 0);
    let measured: usize = record
        .cycles
        .iter()
        .zip(&table)
        .map(|(cycle, table)| tops_measured(cycle, table).len())
        .sum();
    assert!(measured >= 3, "{measured} tops measured");
    assert_eq!(record.sorted(), 8, "{:?}", record.left);
}

/// A plug, its long axis along x, with 40 mm blocks 9 mm off its ends
/// (pre-shaped fingers closing along it land on them) and a crushed cup
/// 30 mm off its side (fully open fingers closing across it land on the
/// cup). Pre-shaped across it is the one grasp, and the gripper's body then
/// spans the cup, which the planning frame's edge clips: taken for as tall
/// as the tallest part it would block it (the cell before this test found
/// no grasp), so its top is measured from straight above (within 5 mm of
/// the simulator's 28 mm, as every top measured is), and being lower than
/// the body's underside it lets the plug be sorted at the first try,
/// nothing met.
#[test]
fn neighbours_the_planning_frame_clips_are_measured_from_above_and_passed_under() {
    let sim = SimCell::new(SimConfig::default(), 29).expect("default sim");
    let plug = sim
        .place_part(LibraryPart::Plug.part(), PartPose::new(40.0, 0.0, 0.0))
        .expect("fits");
    for x in [-13.0, 93.0] {
        sim.place_part(LibraryPart::SquareBlock.part(), PartPose::new(x, 0.0, 0.0))
            .expect("fits");
    }
    sim.place_part(
        LibraryPart::CrushedCup.part(),
        PartPose::new(40.0, 72.0, 0.0),
    )
    .expect("fits");
    let mut config = CellConfig::default();
    config.tray.order = vgr::cell::PickOrder::Nearest;
    config.tray.max_cycles = 1;
    let table = sim.parts_on_table();
    let (record, collisions, _) = clear(&sim, config);
    let first = &record.cycles[0];
    assert!(first.outcome.is_sorted(), "{}", first.outcome);
    assert_eq!(first.attempts.len(), 1);
    assert!(first.attempts[0].pose.opening_mm.is_some(), "pre-shaped");
    assert_eq!(collisions, 0);
    assert_eq!(
        sim.part(plug).expect("placed").location,
        PartLocation::Bin("reject".into())
    );
    let measured = tops_measured(first, &table);
    let cup = measured
        .iter()
        .filter(|name| *name == "crushed cup")
        .count();
    assert_eq!(cup, 1, "the crushed cup's top measured once: {measured:?}");
}

/// A cup the home view cuts at its right edge, with no search pattern to
/// show it whole: the survey has nothing it may choose, so the camera goes
/// straight above the clipped piece, sees the cup whole there, and the cup
/// is sorted. Before, the tray ended "cleared" with the cup on the table
/// and on no list.
#[test]
fn a_part_the_survey_sees_only_clipped_is_looked_at_from_above_and_sorted() {
    let mut config = CellConfig::default();
    config.search.rings = 0;
    config.tray.max_cycles = 3;
    let home = config.motion.home;
    let camera = config.eye_camera;
    let edge = camera
        .backproject_to_plane(&home, f64::from(camera.width) - 1.0, camera.cy, 58.0)
        .expect("the edge of the view meets the cup's top");
    let sim = SimCell::new(SimConfig::default(), 31).expect("default sim");
    let cup = sim
        .place_part(
            LibraryPart::GoodCup.part(),
            PartPose::new(edge.x, edge.y, 0.0),
        )
        .expect("fits");
    let (record, collisions, _) = clear(&sim, config);
    let first = &record.cycles[0];
    assert!(first.outcome.is_sorted(), "{}", first.outcome);
    assert!(
        first
            .events
            .iter()
            .any(|e| matches!(e, vgr::cell::Event::FoundBySearch { .. })),
        "found from above the clipped piece: {:?}",
        first.events
    );
    assert_eq!(collisions, 0);
    assert_eq!(
        sim.part(cup).expect("placed").location,
        PartLocation::Bin("accept".into())
    );
    assert_eq!(record.end, TrayEnd::Cleared);
    assert!(record.left.is_empty(), "{:?}", record.left);
}
