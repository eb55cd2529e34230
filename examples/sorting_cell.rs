//! The main job: the sorting cell of thesis §8.3 on the simulated cell.
//!
//! ```sh
//! cargo run --release --example sorting_cell -- [--seed N] [--parts N]
//!     [--strategy visual-servo|look-and-move|neural] [--config FILE] [--out DIR]
//!     [--record run.mcap] [--tray N [--trays K] [--json]]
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
use vgr::cell::recording::CellRecorder;
use vgr::cell::{
    Calibration, CalibrationModels, CellConfig, Devices, Grade, LeftReason, PartRecord,
    SequenceFrames, SortingCell, TrayFrames, calibrate, measure_grasp_correction,
    quick_calibration_plan,
};
use vgr::drivers::record::{CameraRole, Recorded, Recorder};
use vgr::hal::{Arm, Camera, Gripper};
use vgr::scenarios::{Scenario, approach_move, random_scenarios, sim_devices, thesis_scenarios};
use vgr::servo::Strategy;
use vgr::sim::{
    LibraryPart, Nudge, PartPose, SimArm, SimCamera, SimCell, SimConfig, SimGripper, TrayConfig,
};
use vgr::trays::run_tray_observed;

#[path = "support/table.rs"]
mod table;
use table::print_table;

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
    /// Where the nine-frame sequence of each part is written (with `--tray`,
    /// each tray's sequence, in `trays/` under it).
    #[arg(long, default_value = "out/sorting")]
    out: PathBuf,
    /// Record the run (every device call, the plans, the records) to this
    /// MCAP file; `cargo run --release --example replay -- FILE` re-runs it.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Clear seeded trays of this many parts instead (issue 15), scored
    /// against the simulator's world; each tray's sequence picture is
    /// written to `OUT/trays/tray_K.png`.
    #[arg(long)]
    tray: Option<usize>,
    /// How many trays, with `--tray`.
    #[arg(long, default_value_t = 20)]
    trays: u64,
    /// With `--tray`: print one JSON object with the totals.
    #[arg(long)]
    json: bool,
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
    let models = match config.positioning.strategy {
        Strategy::VisualServo => CalibrationModels::default(),
        _ => calibrate_on(&sim, &config)?,
    };
    let calibration = models.calibration();
    if config.motion.grasp_correction_mm == [0.0, 0.0] {
        config.motion.grasp_correction_mm = grasp_correction_on(&sim, &config)?;
    }
    if let Some(parts) = args.tray {
        return run_trays(&args, parts, &sim, &config, &calibration);
    }
    let rows = match &args.record {
        Some(path) => {
            let recorder = Recorder::create(path)?;
            let mut cell_recorder = CellRecorder::new(&recorder);
            cell_recorder.write_setup(&config, &models)?;
            let use_clock = |sim: &SimCell| {
                let clock = sim.clone();
                recorder.set_clock(move || clock.time());
            };
            let devices = |sim: &SimCell| recorded_devices(sim, &recorder);
            let batch = Batch {
                args: &args,
                config: &config,
                calibration: &calibration,
                devices: &devices,
                use_clock: &use_clock,
            };
            let rows = batch.sort(&sim, Some(&mut cell_recorder))?;
            let summary = recorder.finish()?;
            let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
            log::info!(
                "recorded {} messages of {} cycles to {}: {:.2} MB ({:.0} kB per cycle)",
                summary.messages,
                rows.len(),
                path.display(),
                bytes as f64 / 1e6,
                bytes as f64 / 1e3 / rows.len().max(1) as f64
            );
            rows
        }
        None => {
            let batch = Batch {
                args: &args,
                config: &config,
                calibration: &calibration,
                devices: &sim_devices,
                use_clock: &|_| {},
            };
            batch.sort(&sim, None)?
        }
    };
    print_table(&rows);
    log::info!("wall time {:.2} s", wall.elapsed().as_secs_f64());
    Ok(())
}

/// `--tray N`: seeded trays of `parts` parts, each cleared by a fresh cell
/// and scored against the simulator's world.
fn run_trays(
    args: &Args,
    parts: usize,
    sim: &SimCell,
    config: &CellConfig,
    calibration: &Calibration,
) -> Result<(), Box<dyn std::error::Error>> {
    let tray = TrayConfig {
        parts,
        ..TrayConfig::default()
    };
    let (mut total, mut sorted, mut correct, mut first, mut collisions, mut left, mut unaccounted) =
        (0, 0, 0, 0, 0, 0, 0);
    let mut left_parts = Vec::new();
    if !args.json {
        println!(
            "{:<5} {:>5} {:>6} {:>7} {:>9} {:>10} {:>4} {:>11} {:>6}",
            "tray",
            "parts",
            "sorted",
            "correct",
            "first try",
            "collisions",
            "left",
            "unaccounted",
            "cycles"
        );
    }
    let pictures = args.out.join("trays");
    std::fs::create_dir_all(&pictures)?;
    for k in 0..args.trays {
        let mut frames = TrayFrames::new();
        let seed = args.seed.wrapping_add(k);
        let score = run_tray_observed(sim, &tray, seed, config, calibration, &mut frames)?;
        let title = format!(
            "TRAY {k} (SEED {seed}): {} PARTS, {} SORTED, {} LEFT",
            score.parts,
            score.sorted,
            score.parts - score.sorted
        );
        frames
            .sequence_image(&score.record, &title, 3)
            .save(pictures.join(format!("tray_{k:02}.png")))?;
        if !args.json {
            println!(
                "{:<5} {:>5} {:>6} {:>7} {:>9} {:>10} {:>4} {:>11} {:>6}",
                k,
                score.parts,
                score.sorted,
                score.correct,
                score.first_try,
                score.neighbour_collisions,
                score.record.left.len(),
                score.unaccounted,
                score.record.cycles.len()
            );
        }
        total += score.parts;
        sorted += score.sorted;
        correct += score.correct;
        first += score.first_try;
        collisions += score.neighbour_collisions;
        left += score.record.left.len();
        unaccounted += score.unaccounted;
        for l in &score.record.left {
            let reason = match &l.reason {
                LeftReason::Merged => "merged with a touching part".to_string(),
                LeftReason::GaveUp { attempts, last } => {
                    format!("gave up after {attempts} ({last})")
                }
                LeftReason::OutOfCycles => "the cycles ran out".to_string(),
                LeftReason::NeverWhole => "never seen whole".to_string(),
                other => format!("{other:?}"),
            };
            left_parts.push(format!(
                "tray {k}: ({:.0}, {:.0}) mm: {reason}",
                l.at[0], l.at[1]
            ));
        }
    }
    let fraction = |n: usize, d: usize| if d == 0 { 0.0 } else { n as f64 / d as f64 };
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "trays": args.trays,
                "parts": total,
                "sorted": fraction(sorted, total),
                "first_try_grasps": fraction(first, sorted),
                "neighbour_collisions": collisions,
                "accuracy": fraction(correct, sorted),
                "left": left,
                "unaccounted": unaccounted,
            })
        );
    } else {
        println!();
        for line in &left_parts {
            println!("left on {line}");
        }
        println!();
        println!(
            "{} trays, {total} parts: sorted {sorted} ({:.1} %), first-try grasps {first} of the sorted ({:.1} %), \
             accuracy {correct}/{sorted} ({:.1} %), neighbour collisions {collisions}, left {left} (each with its reason), unaccounted {unaccounted}",
            args.trays,
            100.0 * fraction(sorted, total),
            100.0 * fraction(first, sorted),
            100.0 * fraction(correct, sorted),
        );
    }
    Ok(())
}

/// One row of the table: the part's name, its true grade, its record.
type Row = (String, Grade, PartRecord);

/// The simulator's devices, each recording into `recorder`.
fn recorded_devices(
    sim: &SimCell,
    recorder: &Recorder,
) -> Devices<Recorded<SimCamera>, Recorded<SimCamera>, Recorded<SimArm>, Recorded<SimGripper>> {
    Devices::new(
        Recorded::camera(sim.eye_camera(), recorder, CameraRole::Eye),
        Recorded::camera(sim.side_camera(), recorder, CameraRole::Side),
        Recorded::device(sim.arm(), recorder),
        Recorded::device(sim.gripper(), recorder),
    )
}

/// The batch the main job sorts, over devices made by `devices` (the
/// simulator's, or recorded ones; `use_clock` points the recording's clock
/// at a simulated cell).
struct Batch<'a, E, S, A, G> {
    args: &'a Args,
    config: &'a CellConfig,
    calibration: &'a Calibration,
    devices: &'a dyn Fn(&SimCell) -> Devices<E, S, A, G>,
    use_clock: &'a dyn Fn(&SimCell),
}

impl<E: Camera, S: Camera, A: Arm, G: Gripper> Batch<'_, E, S, A, G> {
    /// A cell on `sim`'s devices, timed by its clock.
    fn cell_on(&self, sim: &SimCell) -> Result<SortingCell<'static, E, S, A, G>, vgr::cell::Error> {
        (self.use_clock)(sim);
        let clock = sim.clone();
        Ok(SortingCell::new(
            self.config.clone(),
            (self.devices)(sim),
            self.calibration.clone(),
        )?
        .with_clock(move || clock.time().as_secs_f64()))
    }

    /// The thesis' scenarios, the recovery demo, the random parts.
    fn sort(
        &self,
        sim: &SimCell,
        mut recorder: Option<&mut CellRecorder>,
    ) -> Result<Vec<Row>, Box<dyn std::error::Error>> {
        let args = self.args;
        let mut cell = self.cell_on(sim)?;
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
            rows.push((scenario.name.clone(), scenario.expected(), record));
            Ok(())
        };
        // The cell keeps no frames; this observer keeps each cycle's for its picture.
        let mut frames = SequenceFrames::new();
        for scenario in &thesis {
            scenario.present(sim)?;
            let record = sort_one(&mut cell, scenario, &mut frames, recorder.as_deref_mut())?;
            report(scenario, record, &frames)?;
        }
        let (scenario, record, demo_frames) = self.recovery_demo(recorder.as_deref_mut())?;
        report(&scenario, record, &demo_frames)?;
        (self.use_clock)(sim);
        for scenario in &random {
            scenario.present(sim)?;
            let record = sort_one(&mut cell, scenario, &mut frames, recorder.as_deref_mut())?;
            report(scenario, record, &frames)?;
        }
        progress.finish_and_clear();
        Ok(rows)
    }

    /// A good cup pushed 25 mm after its grasp was planned (the simulator's
    /// nudge fault at the approach move): the first grasp closes on nothing,
    /// the cell looks again and the retry holds. Run on a fresh cell, after a
    /// dry run on an identical one (not recorded) to learn which move the
    /// approach is.
    fn recovery_demo(
        &self,
        recorder: Option<&mut CellRecorder>,
    ) -> Result<(Scenario, PartRecord, SequenceFrames), Box<dyn std::error::Error>> {
        let seed = self.args.seed;
        let mut scenario = thesis_scenarios().remove(0);
        let dry_sim = SimCell::new(SimConfig::default(), seed)?;
        scenario.present(&dry_sim)?;
        let clock = dry_sim.clone();
        let mut dry_cell = SortingCell::new(
            self.config.clone(),
            sim_devices(&dry_sim),
            self.calibration.clone(),
        )?
        .with_clock(move || clock.time().as_secs_f64());
        let mut frames = SequenceFrames::new();
        let dry = dry_cell.sort_one_observed(&mut frames);
        let Some(at_move) = approach_move(&dry) else {
            return Ok((scenario, dry, frames));
        };
        scenario.name = "good cup, pushed at approach".into();
        scenario.faults.nudge = Some(Nudge {
            at_move,
            dx: 20.0,
            dy: -15.0,
            dtheta: 0.3,
        });
        let sim = SimCell::new(SimConfig::default(), seed)?;
        scenario.present(&sim)?;
        let mut cell = self.cell_on(&sim)?;
        let record = sort_one(&mut cell, &scenario, &mut frames, recorder)?;
        Ok((scenario, record, frames))
    }
}

/// One cycle, observed by `frames` and, when recording, by `recorder`.
fn sort_one<E: Camera, S: Camera, A: Arm, G: Gripper>(
    cell: &mut SortingCell<'_, E, S, A, G>,
    scenario: &Scenario,
    frames: &mut SequenceFrames,
    recorder: Option<&mut CellRecorder>,
) -> Result<PartRecord, Box<dyn std::error::Error>> {
    Ok(match recorder {
        Some(recorder) => {
            recorder.note_next_cycle(serde_json::json!({
                "name": scenario.name,
                "expected": scenario.expected().as_str(),
            }));
            let record = cell.sort_one_observed(&mut (&mut *frames, &mut *recorder));
            recorder.finish_cycle(&record)?;
            record
        }
        None => cell.sort_one_observed(frames),
    })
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
) -> Result<CalibrationModels, Box<dyn std::error::Error>> {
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
    Ok(run.models())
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
