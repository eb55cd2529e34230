//! The main job: the sorting cell of thesis §8.3 on the simulated cell.
//!
//! ```sh
//! cargo run --release --example sorting_cell -- [--seed N] [--parts N]
//!     [--strategy visual-servo|look-and-move|neural] [--config FILE] [--out DIR]
//! ```
//!
//! Calibrates (the linear grid and the network's two-box set, recorded on a
//! good cup), then sorts the thesis' five scenarios (good, dented, badly
//! crushed, marginal oval cup, plug contaminant), a good cup pushed after its
//! grasp was planned (the failed-grasp recovery), and a seeded batch of
//! random parts; prints a line per part, then the table and the totals, and
//! writes each part's nine-frame sequence to `out/sorting/`.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Parser, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use vgr::cell::positioning::{Positioner, VisionEstimator};
use vgr::cell::{
    Calibration, CellConfig, Devices, PartRecord, SequenceFrames, SortingCell, calibrate,
    measure_grasp_correction, quick_calibration_plan,
};
use vgr::scenarios::{Scenario, approach_move, random_scenarios, sim_devices, thesis_scenarios};
use vgr::servo::Strategy;
use vgr::sim::{LibraryPart, Nudge, PartPose, SimCell, SimConfig};

/// The positioning strategy, as the command line names it.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum StrategyArg {
    /// Pure visual servoing (no calibration run).
    VisualServo,
    /// One move by the linear calibration, then servoing.
    LookAndMove,
    /// One move by the neural calibration, then servoing (the thesis' cell).
    Neural,
}

impl From<StrategyArg> for Strategy {
    fn from(s: StrategyArg) -> Self {
        match s {
            StrategyArg::VisualServo => Strategy::VisualServo,
            StrategyArg::LookAndMove => Strategy::LookAndMoveHybrid,
            StrategyArg::Neural => Strategy::NeuralHybrid,
        }
    }
}

/// The sorting cell of thesis §8.3 on the simulated cell: calibrate, sort the
/// thesis' scenarios, a pushed cup and a seeded random batch, print the table.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Seed of the simulator and of the random batch.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Random parts after the thesis scenarios.
    #[arg(long, default_value_t = 8)]
    parts: usize,
    /// Positioning strategy (default: the configuration's, the neural hybrid).
    #[arg(long, value_enum)]
    strategy: Option<StrategyArg>,
    /// A TOML cell configuration (see examples/cell.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where the nine-frame sequence of each part is written.
    #[arg(long, default_value = "out/sorting")]
    out: PathBuf,
}

fn main() -> std::process::ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            log::error!("{e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let wall = Instant::now();
    let mut config = match &args.config {
        Some(path) => CellConfig::from_toml_file(path)?,
        None => CellConfig::default(),
    };
    if let Some(s) = args.strategy {
        config.positioning.strategy = s.into();
    }
    std::fs::create_dir_all(&args.out)?;

    let sim = SimCell::new(SimConfig::default(), args.seed)?;
    log::info!(
        "strategy: {}; seed {}; {} random parts after the thesis scenarios",
        config.positioning.strategy,
        args.seed,
        args.parts
    );
    // Visual servoing needs no computed kinematics; the hybrids do.
    let calibration = match config.positioning.strategy {
        Strategy::VisualServo => Calibration::default(),
        _ => calibrate_on(&sim, &config)?,
    };
    if config.motion.grasp_correction_mm == [0.0, 0.0] {
        config.motion.grasp_correction_mm = grasp_correction_on(&sim, &config)?;
    }
    let mut cell = SortingCell::new(config.clone(), sim_devices(&sim), calibration.clone())?;
    let clock = sim.clone();
    cell = cell.with_clock(move || clock.time().as_secs_f64());

    let thesis = thesis_scenarios();
    let random = random_scenarios(args.seed, args.parts);
    let total = thesis.len() + 1 + random.len();
    let progress = ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} parts {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut rows = Vec::new();
    let mut report = |scenario: &Scenario,
                      record: PartRecord,
                      frames: &SequenceFrames|
     -> Result<(), Box<dyn std::error::Error>> {
        let i = rows.len();
        progress.suspend(|| {
            log::info!(
                "[{:>2}/{total}] {:<30} {} in {:.1} s sim",
                i + 1,
                scenario.name,
                record.outcome,
                record.time_s.unwrap_or(f64::NAN)
            )
        });
        progress.inc(1);
        let file = args
            .out
            .join(format!("{:02}_{}.png", i + 1, slug(&scenario.name)));
        frames
            .sequence_image(
                &record,
                &format!("{} {}", i + 1, scenario.name.to_uppercase()),
                2,
            )
            .save(&file)?;
        rows.push((scenario.clone(), scenario.expected(), record));
        Ok(())
    };
    // The cell keeps no frames; this observer keeps each cycle's for its picture.
    let mut frames = SequenceFrames::new();
    for scenario in &thesis {
        scenario.present(&sim)?;
        let record = cell.sort_one_observed(&mut frames);
        report(scenario, record, &frames)?;
    }
    let (scenario, record, demo_frames) = recovery_demo(args.seed, &config, &calibration)?;
    report(&scenario, record, &demo_frames)?;
    for scenario in &random {
        scenario.present(&sim)?;
        let record = cell.sort_one_observed(&mut frames);
        report(scenario, record, &frames)?;
    }
    progress.finish_and_clear();
    print_table(&rows);
    log::info!("wall time {:.2} s", wall.elapsed().as_secs_f64());
    Ok(())
}

/// A good cup pushed 25 mm after its grasp was planned (the simulator's
/// nudge fault at the approach move): the first grasp closes on nothing, the
/// cell looks again and the retry holds. Run on a fresh cell, after a dry run
/// on an identical one to learn which move the approach is.
fn recovery_demo(
    seed: u64,
    config: &CellConfig,
    calibration: &Calibration,
) -> Result<(Scenario, PartRecord, SequenceFrames), Box<dyn std::error::Error>> {
    let mut scenario = thesis_scenarios().remove(0);
    let fresh = |scenario: &Scenario| -> Result<_, Box<dyn std::error::Error>> {
        let sim = SimCell::new(SimConfig::default(), seed)?;
        scenario.present(&sim)?;
        let clock = sim.clone();
        let mut cell = SortingCell::new(config.clone(), sim_devices(&sim), calibration.clone())?
            .with_clock(move || clock.time().as_secs_f64());
        let mut frames = SequenceFrames::new();
        let record = cell.sort_one_observed(&mut frames);
        Ok((record, frames))
    };
    let (dry, dry_frames) = fresh(&scenario)?;
    let Some(at_move) = approach_move(&dry) else {
        return Ok((scenario, dry, dry_frames));
    };
    scenario.name = "good cup, pushed at approach".into();
    scenario.faults.nudge = Some(Nudge {
        at_move,
        dx: 20.0,
        dy: -15.0,
        dtheta: 0.3,
    });
    let (record, frames) = fresh(&scenario)?;
    Ok((scenario, record, frames))
}

/// The hand-eye residual, measured on a good cup placed at a known spot.
fn grasp_correction_on(
    sim: &SimCell,
    config: &CellConfig,
) -> Result<[f64; 2], Box<dyn std::error::Error>> {
    let spot = [40.0, 0.0];
    sim.clear_parts();
    sim.place_part(
        LibraryPart::GoodCup.part(),
        PartPose::new(spot[0], spot[1], 0.0),
    )?;
    let mut rig = Devices::new(sim.eye_camera(), sim.side_camera(), sim.arm(), ());
    // Over the part as every cycle sees it: centred, at the grasp height.
    let geometry = vgr::kinematics::ServoGeometry::from_cameras(
        &config.eye_camera,
        &config.side_camera,
        -config.side_camera.position[0],
    )?;
    let positioner = Positioner::new(
        Strategy::VisualServo,
        geometry,
        VisionEstimator {
            eye: config.vision.target,
            side: config.vision.side,
        },
    );
    rig.move_to(config.motion.home)?;
    positioner
        .run(
            &mut rig,
            &positioner.default_desired(config.positioning.desired_w_px),
        )?
        .require_converged()?;
    let correction = measure_grasp_correction(&mut rig, config, spot, 5)?;
    sim.clear_parts();
    log::info!(
        "grasp correction measured on a cup at ({:.0}, {:.0}) mm: ({:+.2}, {:+.2}) mm in the tool frame",
        spot[0],
        spot[1],
        correction[0],
        correction[1]
    );
    Ok(correction)
}

/// The calibration run of §4.1 and §6.2 on a good cup at the table centre.
fn calibrate_on(
    sim: &SimCell,
    config: &CellConfig,
) -> Result<Calibration, Box<dyn std::error::Error>> {
    let t = Instant::now();
    let t_sim = sim.time().as_secs_f64();
    sim.clear_parts();
    sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(40.0, 0.0, 0.0))?;
    let mut rig = Devices::new(sim.eye_camera(), sim.side_camera(), sim.arm(), ());
    let run = calibrate(&mut rig, config, &quick_calibration_plan())?;
    sim.clear_parts();
    let training = run.neural.report();
    log::info!(
        "calibrated on a good cup: reference w = {:.1} px at z = {:.1} mm; linear on {} samples, \
         network on {} ({} epochs, error {:.4}), {} skipped; {:.1} s wall, {:.0} s simulated",
        run.reference_state.w,
        run.reference_pose.z,
        run.linear_samples.len(),
        run.network_samples.len(),
        training.epochs,
        training.final_error,
        run.skipped,
        t.elapsed().as_secs_f64(),
        sim.time().as_secs_f64() - t_sim,
    );
    Ok(run.calibration)
}

fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

fn print_table(rows: &[(Scenario, vgr::cell::Grade, PartRecord)]) {
    println!();
    println!(
        "{:<3} {:<28} {:<7} {:>7} {:<7} {:<4} {:>4} {:>6} {:>3} {:<22} {:>6}",
        "#", "part", "truth", "compact", "decided", "ok", "pos", "cost", "lvl", "outcome", "sim s"
    );
    let mut correct = 0;
    let mut sorted = 0;
    let mut grasped = 0;
    let mut time = 0.0;
    let mut iterations = Vec::new();
    for (i, (s, truth, r)) in rows.iter().enumerate() {
        iterations.extend(r.positioning_iterations());
        let ok = r.grade.map(|d| d == *truth);
        if ok == Some(true) && r.outcome.is_sorted() {
            correct += 1;
        }
        if r.outcome.is_sorted() {
            sorted += 1;
        }
        let attempt = r.successful_attempt();
        if attempt.is_some() {
            grasped += 1;
        }
        time += r.time_s.unwrap_or(0.0);
        println!(
            "{:<3} {:<28} {:<7} {:>7} {:<7} {:<4} {:>4} {:>6} {:>3} {:<22} {:>6.1}",
            i + 1,
            s.name,
            truth.as_str(),
            r.compactness.map_or("-".into(), |c| format!("{c:.3}")),
            r.grade.map_or("-", |d| d.as_str()),
            match ok {
                Some(true) => "yes",
                Some(false) => "NO",
                None => "-",
            },
            r.positioning_iterations()
                .map_or("-".into(), |n| n.to_string()),
            attempt.map_or("-".into(), |a| format!("{:.3}", a.cost)),
            attempt.map_or("-".into(), |a| a.level.to_string()),
            format!(
                "{}{}",
                r.outcome.label(),
                if r.attempts.len() > 1 { " (retry)" } else { "" }
            ),
            r.time_s.unwrap_or(f64::NAN)
        );
        if !r.outcome.is_sorted() {
            println!("      {}; the part: {}", r.outcome, r.fate);
        }
    }
    let n = rows.len().max(1) as f64;
    println!();
    println!(
        "sorting accuracy {}/{} ({:.0} %), grasp success {}/{} ({:.0} %), sorted {}/{}, mean cycle {:.1} s simulated",
        correct,
        rows.len(),
        100.0 * correct as f64 / n,
        grasped,
        rows.len(),
        100.0 * grasped as f64 / n,
        sorted,
        rows.len(),
        time / n
    );
    if !iterations.is_empty() {
        let mean = iterations.iter().sum::<usize>() as f64 / iterations.len() as f64;
        iterations.sort_unstable();
        println!(
            "positioning: mean {mean:.2} moves, median {}, max {} (computed move included)",
            iterations[iterations.len() / 2],
            iterations[iterations.len() - 1]
        );
    }
}
