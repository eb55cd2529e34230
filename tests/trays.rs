//! Issue 15: clearing a table of several parts, judged against the
//! simulator's world: every part ends in a bin or is listed as left with its
//! reason, no finger meets a neighbour, and parts the side camera can see
//! clearly are sorted.

use std::sync::OnceLock;

use vgr::cell::{Calibration, CellConfig, LeftReason, TrayEnd};
use vgr::scenarios::{calibrate_on_fresh_sim, small_calibration_plan};
use vgr::sim::{LibraryPart, PartLocation, PartPose, SimCell, SimConfig, TrayConfig};
use vgr::trays::{run_tray, tray_devices};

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
        let score = run_tray(
            &sim,
            &TrayConfig::default(),
            seed,
            &CellConfig::default(),
            &calibration(),
        )
        .expect("the tray fits");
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
                LeftReason::Merged | LeftReason::GaveUp { .. }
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
