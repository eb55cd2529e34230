//! Re-runs a recorded cell run (`sorting_cell --record run.mcap`) through
//! the same cell code on replayed devices, prints the same table, then
//! "replay identical" or the first divergence.
//!
//! ```sh
//! cargo run --release --example replay -- run.mcap [--config FILE] [--json]
//! ```
//!
//! With `--config FILE`, the cell runs with the recorded configuration
//! changed by the keys the TOML file sets (the others stay as recorded):
//! change a planner parameter, say, and see in which cycle and at which
//! command the run leaves the recorded path.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use vgr::cell::recording::replay;
use vgr::cell::{CellConfig, Grade};
use vgr::drivers::replay::ReplayLog;

#[path = "support/table.rs"]
mod table;
use table::print_table;

/// Replays a recorded run and reports whether it is identical.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The recording.
    file: PathBuf,
    /// Change the recorded configuration by the keys this TOML file sets.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<ExitCode, Box<dyn std::error::Error>> {
    let args = Args::parse();
    let log = ReplayLog::open(&args.file)?;
    let config = match &args.config {
        Some(path) => Some(changed_config(&log, &std::fs::read_to_string(path)?)?),
        None => None,
    };
    let report = replay(&log, config)?;
    let identical = report.identical();
    if args.json {
        let divergence = report.divergence.as_ref().map(|d| {
            serde_json::json!({
                "cycle": d.cycle, "device": d.device, "recorded": d.recorded, "now": d.now,
            })
        });
        println!(
            "{}",
            serde_json::json!({
                "cycles": report.cycles.len(),
                "identical": identical,
                "first_divergence": divergence,
                "first_differing_cycle": report.first_differing_cycle(),
            })
        );
    } else {
        let rows: Vec<_> = report
            .cycles
            .iter()
            .map(|c| {
                let note = &c.start.note;
                let name = note["name"].as_str().unwrap_or("(unnamed)").to_string();
                let truth = match note["expected"].as_str() {
                    Some("accept") => Grade::Accept,
                    _ => Grade::Reject,
                };
                (name, truth, c.record.clone())
            })
            .collect();
        print_table(&rows);
        println!();
        match (&report.divergence, report.first_differing_cycle()) {
            _ if identical => println!("replay identical ({} cycles)", report.cycles.len()),
            (Some(d), _) => println!("first divergence: {d}"),
            (None, Some(k)) => println!(
                "cycle {k} differs from its recorded record: {}",
                report.cycles[k].difference.as_deref().unwrap_or("?")
            ),
            (None, None) => println!(
                "recorded calls left unreplayed (eye, side, arm, gripper): {:?}",
                report.unreplayed
            ),
        }
    }
    Ok(if identical {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The recorded configuration with the keys of `changes` (TOML) set.
fn changed_config(
    log: &ReplayLog,
    changes: &str,
) -> Result<CellConfig, Box<dyn std::error::Error>> {
    let recorded = log
        .messages(vgr::cell::recording::topics::CONFIG)
        .first()
        .ok_or("the recording has no configuration")?;
    let recorded: CellConfig = serde_json::from_slice(&recorded.data)?;
    let mut table = toml::Table::try_from(&recorded)?;
    merge(&mut table, toml::from_str(changes)?);
    let config: CellConfig = toml::Value::Table(table).try_into()?;
    config.validate()?;
    Ok(config)
}

/// Sets every key of `changes` in `base`, table by table.
fn merge(base: &mut toml::Table, changes: toml::Table) {
    for (key, value) in changes {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(change)) => merge(inner, change),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}
