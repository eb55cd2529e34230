//! The fault campaign of issue 14, long version: seeded sorting cycles on the
//! simulated cell with random fault knobs and random valid configurations,
//! each checked against the simulator's world (see `vgr::campaign`).
//!
//! ```text
//! cargo run --release --example fault_campaign -- --cycles 5000 [--seed 14] [--json]
//! ```

use std::process::ExitCode;

use clap::Parser;
use vgr::campaign::{CampaignReport, CampaignSpec, MAX_CYCLE_S, run_campaign};
use vgr::cell::CellConfig;
use vgr::scenarios::{calibrate_on_fresh_sim, small_calibration_plan};

/// Runs the fault campaign and prints its figures; exits non-zero on any
/// violation.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Cycles to run.
    #[arg(long, default_value_t = 2000)]
    cycles: usize,
    /// The campaign's seed (the test in tests/fault_campaign.rs uses 14).
    #[arg(long, default_value_t = 14)]
    seed: u64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<ExitCode, Box<dyn std::error::Error>> {
    let args = Args::parse();
    let calibration =
        calibrate_on_fresh_sim(11, &CellConfig::default(), &small_calibration_plan())?;
    let spec = CampaignSpec {
        seed: args.seed,
        cycles: args.cycles,
    };
    let start = std::time::Instant::now();
    let report = run_campaign(&spec, &calibration);
    let wall = start.elapsed().as_secs_f64();
    if args.json {
        println!("{}", json(&report));
    } else {
        print_table(&report, wall);
    }
    Ok(if report.violations.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn print_table(report: &CampaignReport, wall_s: f64) {
    let f = &report.faults;
    println!(
        "{} cycles ({} with a part), {:.1} s wall",
        report.cycles, report.with_part, wall_s
    );
    println!(
        "faults injected: {} knobs (eye drops {}, side drops {}, random drops {}, noise bursts {}, \
         vanishing part {}, occlusion {}, arm fault {}, nudge {})",
        f.total(),
        f.eye_drops,
        f.side_drops,
        f.random_drops,
        f.noise_bursts,
        f.vanish,
        f.occlusion,
        f.arm_fault,
        f.nudge
    );
    println!(
        "dropped frames served and recorded: {}",
        report.dropped_frames
    );
    println!("outcomes:");
    for (label, n) in &report.outcomes {
        println!("  {n:>6}  {label}");
    }
    println!("where the parts went:");
    for (fate, n) in &report.fates {
        println!("  {n:>6}  {fate}");
    }
    println!(
        "longest cycle {:.1} s simulated (bound {MAX_CYCLE_S} s)",
        report.max_cycle_s
    );
    println!("violations: {}", report.violations.len());
    for v in report.violations.iter().take(20) {
        println!("  cycle {}: {}", v.cycle, v.what);
    }
}

fn json(report: &CampaignReport) -> serde_json::Value {
    let f = &report.faults;
    serde_json::json!({
        "cycles": report.cycles,
        "with_part": report.with_part,
        "faults": {
            "total": f.total(),
            "eye_drops": f.eye_drops,
            "side_drops": f.side_drops,
            "random_drops": f.random_drops,
            "noise_bursts": f.noise_bursts,
            "vanish": f.vanish,
            "occlusion": f.occlusion,
            "arm_fault": f.arm_fault,
            "nudge": f.nudge,
        },
        "dropped_frames": report.dropped_frames,
        "outcomes": report.outcomes,
        "fates": report.fates,
        "max_cycle_s": report.max_cycle_s,
        "violations": report.violations.iter().map(|v| serde_json::json!({"cycle": v.cycle, "what": v.what})).collect::<Vec<_>>(),
    })
}
