//! Issue 14's campaign in the repository: 200 seeded sorting cycles with
//! random faults and random valid configurations, every one checked against
//! the simulator's world (see `vgr::campaign`). The long version:
//! `cargo run --release --example fault_campaign -- --cycles 5000`.

use vgr::campaign::{CampaignSpec, run_campaign};
use vgr::cell::CellConfig;
use vgr::scenarios::{calibrate_on_fresh_sim, small_calibration_plan};

#[test]
fn two_hundred_faulty_cycles_break_no_invariant() {
    let calibration = calibrate_on_fresh_sim(11, &CellConfig::default(), &small_calibration_plan())
        .expect("calibration converges");
    let report = run_campaign(
        &CampaignSpec {
            seed: 14,
            cycles: 200,
        },
        &calibration,
    );
    assert!(
        report.violations.is_empty(),
        "{} violations, first: {:#?}",
        report.violations.len(),
        &report.violations[..report.violations.len().min(5)]
    );
    // The campaign exercised what it is for: faults of every kind, parts
    // sorted and parts not, frames dropped.
    let f = report.faults;
    assert!(
        f.eye_drops > 0 && f.side_drops > 0 && f.arm_fault > 0 && f.vanish > 0,
        "{f:?}"
    );
    assert!(
        f.occlusion > 0 && f.nudge > 0 && f.random_drops > 0 && f.noise_bursts > 0,
        "{f:?}"
    );
    let sorted: usize = report
        .outcomes
        .iter()
        .filter(|(label, _)| label.starts_with("sorted"))
        .map(|(_, n)| n)
        .sum();
    assert!(sorted > 50 && sorted < 200, "{:?}", report.outcomes);
    assert!(report.dropped_frames > 0);
    println!("{report:#?}");
}
