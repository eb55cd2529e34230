//! The thesis' positioning experiments (§8.1, Tables 2–5, Figs. 22–33) on the
//! simulated cell, plus 200 seeded random starts.
//!
//! ```text
//! cargo run --release --example positioning -- --seed 1 --starts 200 --out out/positioning
//! ```
//!
//! 1. Calibrates on a cup: servoes onto it, records the linear grid and the
//!    two-box set by moving the arm, fits the linear and neural calibrations.
//! 2. Tables 2–3: the single computed move of each calibration (8 cup starts;
//!    backing, crushed cup, elbow, plug once each).
//! 3. Tables 4–5: visual servoing and both hybrids to ±5 px from the same starts.
//! 4. `--starts` random starts (random part, place and start, some outside
//!    the network's training domain): success, iterations, error, time.
//! 5. Writes RMS-per-iteration plots and frame sequences as PNG to `--out`.

#[path = "support/plot.rs"]
mod plot;

use std::path::{Path, PathBuf};

use clap::Parser;
use image::{GrayImage, imageops};
use indicatif::ProgressBar;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vgr::cell::positioning::{Positioner, PositioningRun, VisionEstimator};
use vgr::cell::{CalibrationPlan, Devices, record_and_fit};
use vgr::hal::WorldPose;
use vgr::kinematics::ServoGeometry;
use vgr::servo::{GainSchedule, ServoConfig, Strategy};
use vgr::sim::{LibraryPart, PartPose, SimArm, SimCamera, SimCell, SimConfig};

type SimRig = Devices<SimCamera, SimCamera, SimArm, ()>;
type AnyError = Box<dyn std::error::Error>;

/// The grasping state of §8.3: the target centred, 155 px gap in the side view.
const DESIRED_W: f64 = 155.0;

/// The positioning experiments of thesis §8.1–§8.2 on the simulated cell:
/// calibration, the single computed move, servoing to ±5 px, random starts.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Seed of the simulator and of the random starts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Random starts for the robustness table.
    #[arg(long, default_value_t = 200)]
    starts: usize,
    /// Where the plots and frame sequences go.
    #[arg(long, default_value = "out/positioning")]
    out: PathBuf,
}

/// One experiment: a part at a place, the arm at a start.
#[derive(Debug, Clone, Copy)]
struct Scene {
    part: LibraryPart,
    at: PartPose,
    start: WorldPose,
}

/// The tool pose whose nominal camera is right above `(x, y)`, `gap` mm
/// above a part `height` tall, shifted by `(dx, dy)`.
fn pose_over(x: f64, y: f64, height: f64, gap: f64, dx: f64, dy: f64) -> WorldPose {
    let offset = ServoGeometry::default().mount_offset;
    WorldPose::new(x - offset[0] + dx, y - offset[1] + dy, height + gap, 0.0)
}

fn set_scene(cell: &SimCell, rig: &mut SimRig, scene: &Scene) -> Result<(), AnyError> {
    cell.clear_parts();
    cell.place_part(scene.part.part(), scene.at)?;
    rig.move_to(scene.start)?;
    Ok(())
}

/// Draws a scene whose start sees the whole part. `wide` starts reach
/// beyond the network's training boxes.
fn random_scene(
    rng: &mut ChaCha8Rng,
    parts: &[LibraryPart],
    wide: bool,
    cell: &SimCell,
    rig: &mut SimRig,
    probe: &Positioner,
) -> Result<Scene, AnyError> {
    for _ in 0..200 {
        let part = parts[rng.random_range(0..parts.len())];
        let at = PartPose::new(
            rng.random_range(-70.0..70.0),
            rng.random_range(-60.0..60.0),
            rng.random_range(-3.1..3.1),
        );
        let height = part.part().height();
        // In-domain starts lie in the network's wide upper training box
        // (±25 × ±19 mm, 45–105 mm above the grasping height, which is about
        // 106 mm above the part top); wide ones reach well beyond it.
        let (reach, gap) = if wide {
            (55.0, rng.random_range(90.0..210.0))
        } else {
            (22.0, rng.random_range(106.0 + 50.0..106.0 + 100.0))
        };
        let start = pose_over(
            at.x,
            at.y,
            height,
            gap,
            rng.random_range(-reach..reach),
            rng.random_range(-reach * 0.75..reach * 0.75),
        );
        let scene = Scene { part, at, start };
        if probe.config.envelope.contains(&start) && set_scene(cell, rig, &scene).is_ok() {
            let (eye, _, state) = probe.measure(rig)?;
            if state.is_ok() && whole_part_in_view(&eye.image) {
                return Ok(scene);
            }
        }
    }
    Err("could not draw a start that sees the part".into())
}

/// True when the bright part does not touch the image border.
fn whole_part_in_view(eye: &GrayImage) -> bool {
    let config = VisionEstimator::default().eye;
    vgr::vision::find_target(eye, &config).is_ok_and(|t| !t.blob.touches_border)
}

/// Runs one positioner on a scene, collecting the frames when asked.
fn run_scene(
    cell: &SimCell,
    rig: &mut SimRig,
    positioner: &Positioner,
    scene: &Scene,
    frames: Option<&mut Vec<(GrayImage, GrayImage)>>,
) -> Result<PositioningRun, AnyError> {
    set_scene(cell, rig, scene)?;
    let desired = positioner.default_desired(DESIRED_W);
    let run = match frames {
        Some(frames) => positioner.run_observed(rig, &desired, |view| {
            frames.push((view.eye.clone(), view.side.clone()));
        })?,
        None => positioner.run(rig, &desired)?,
    };
    Ok(run)
}

fn rms(run: &PositioningRun) -> (f64, f64) {
    let initial = run.trace.initial_rms().unwrap_or(f64::NAN);
    let last = run
        .trace
        .records
        .iter()
        .rev()
        .find_map(|r| r.rms_px())
        .unwrap_or(f64::NAN);
    (initial, last)
}

/// A column of eye-in-hand frames above side-camera frames, half size.
fn frame_strip(frames: &[(GrayImage, GrayImage)]) -> GrayImage {
    let shown: Vec<&(GrayImage, GrayImage)> = frames.iter().take(8).collect();
    let (w, h) = (320u32, 240u32);
    let mut strip = GrayImage::new(w * shown.len().max(1) as u32, 2 * h + 4);
    for (i, (eye, side)) in shown.iter().enumerate() {
        let x = i as i64 * i64::from(w);
        let eye = imageops::resize(eye, w, h, imageops::FilterType::Triangle);
        let side = imageops::resize(side, w, h, imageops::FilterType::Triangle);
        imageops::overlay(&mut strip, &eye, x, 0);
        imageops::overlay(&mut strip, &side, x, i64::from(h) + 4);
    }
    strip
}

struct Summary {
    strategy: Strategy,
    runs: usize,
    converged: usize,
    iterations: Vec<usize>,
    final_rms: Vec<f64>,
    seconds: Vec<f64>,
    outcomes: std::collections::BTreeMap<&'static str, usize>,
    fallback: usize,
    outside_envelope: usize,
}

impl Summary {
    fn new(strategy: Strategy) -> Self {
        Self {
            strategy,
            runs: 0,
            converged: 0,
            iterations: Vec::new(),
            final_rms: Vec::new(),
            seconds: Vec::new(),
            outcomes: Default::default(),
            fallback: 0,
            outside_envelope: 0,
        }
    }

    fn add(&mut self, run: &PositioningRun, envelope: &vgr::servo::Envelope) {
        self.runs += 1;
        *self.outcomes.entry(run.outcome.name()).or_default() += 1;
        if run.trace.used_fallback() {
            self.fallback += 1;
        }
        if !envelope.contains(&run.final_pose) {
            self.outside_envelope += 1;
        }
        if run.is_converged() {
            self.converged += 1;
            self.iterations.push(run.iterations());
            self.final_rms.push(rms(run).1);
            self.seconds.push(run.elapsed_s);
        }
    }

    fn print(&self) {
        let mut it = self.iterations.clone();
        it.sort_unstable();
        let median = if it.is_empty() {
            f64::NAN
        } else if it.len() % 2 == 1 {
            it[it.len() / 2] as f64
        } else {
            (it[it.len() / 2 - 1] + it[it.len() / 2]) as f64 / 2.0
        };
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let it_f: Vec<f64> = it.iter().map(|&n| n as f64).collect();
        let outcomes: Vec<String> = self
            .outcomes
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        println!(
            "{:<22} {:>5.1} % {:>6.1} {:>6.2} {:>4} {:>8.2} {:>8.2} {:>7.2}   {:>3} {:>3}   {}",
            self.strategy.name(),
            100.0 * self.converged as f64 / self.runs.max(1) as f64,
            median,
            mean(&it_f),
            it.last().copied().unwrap_or(0),
            mean(&self.final_rms),
            self.final_rms.iter().copied().fold(0.0, f64::max),
            mean(&self.seconds),
            self.fallback,
            self.outside_envelope,
            outcomes.join(", "),
        );
    }
}

fn main() -> Result<(), AnyError> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)?;
    let cell = SimCell::new(SimConfig::default(), args.seed)?;
    let mut rig = Devices::new(cell.eye_camera(), cell.side_camera(), cell.arm(), ());
    let geometry = ServoGeometry::default();
    let base = Positioner::new(Strategy::VisualServo, geometry, VisionEstimator::default());
    let desired = base.default_desired(DESIRED_W);

    // 1. Calibration on a cup at the table centre.
    let cup = LibraryPart::GoodCup;
    let calibration_scene = Scene {
        part: cup,
        at: PartPose::new(0.0, 0.0, 0.0),
        start: pose_over(0.0, 0.0, cup.part().height(), 130.0, 10.0, -8.0),
    };
    set_scene(&cell, &mut rig, &calibration_scene)?;
    let plan = CalibrationPlan::default();
    let calibration = record_and_fit(&base, &mut rig, &desired, &plan)?;
    let report = calibration.neural.report();
    println!(
        "Calibration: reference pose ({:.1}, {:.1}, {:.1}) mm; {} grid samples, {} two-box samples ({} planned poses skipped); network {} epochs, final error {:.4}",
        calibration.reference_pose.x,
        calibration.reference_pose.y,
        calibration.reference_pose.z,
        calibration.linear_samples.len(),
        calibration.network_samples.len(),
        calibration.skipped,
        report.epochs,
        report.final_error,
    );
    // The tuned per-strategy presets, and Table 1 (scaled) for every strategy
    // as the thesis ran it.
    let positioner = |strategy: Strategy| {
        base.clone()
            .with_strategy(strategy)
            .with_calibration(&calibration.calibration)
    };
    let thesis = |strategy: Strategy| positioner(strategy).with_gains(GainSchedule::thesis());

    // 2.–3. The thesis' trials: 8 cup starts, then four other parts.
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed ^ 0x5eed);
    let mut trials = Vec::new();
    // Trial 8 starts wide, outside the training boxes, like the thesis' trial 8.
    for n in 0..8 {
        trials.push(random_scene(
            &mut rng,
            &[cup],
            n == 7,
            &cell,
            &mut rig,
            &base,
        )?);
    }
    for part in [
        LibraryPart::BackingPlate,
        LibraryPart::CrushedCup,
        LibraryPart::Elbow,
        LibraryPart::Plug,
    ] {
        trials.push(random_scene(
            &mut rng,
            &[part],
            false,
            &cell,
            &mut rig,
            &base,
        )?);
    }

    println!();
    println!("Tables 2 and 3: one computed move (image error in px after the move)");
    println!(
        "{:<3} {:<14} {:<14} {:>8} {:>8} {:>8} {:>8} {:>9}",
        "#", "target", "algorithm", "initial", "|e_u|", "|e_v|", "|e_w|", "final RMS"
    );
    let mut single = [Vec::new(), Vec::new()];
    for (i, scene) in trials.iter().enumerate() {
        for (k, strategy) in [Strategy::LookAndMoveHybrid, Strategy::NeuralHybrid]
            .into_iter()
            .enumerate()
        {
            let one_move = positioner(strategy).with_config(ServoConfig {
                max_iterations: 1,
                ..ServoConfig::default()
            });
            let run = run_scene(&cell, &mut rig, &one_move, scene, None)?;
            let last = run.trace.records.last().and_then(|r| r.error);
            let (initial, final_rms) = rms(&run);
            if let Some(e) = last {
                println!(
                    "{:<3} {:<14} {:<14} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>9.2}{}",
                    i + 1,
                    scene.part.name(),
                    if k == 0 {
                        "Look and Move"
                    } else {
                        "Neural Net"
                    },
                    initial,
                    e.u.abs(),
                    e.v.abs(),
                    e.w.abs(),
                    final_rms,
                    if run.trace.used_fallback() {
                        "  (fallback: linear)"
                    } else {
                        ""
                    },
                );
                single[k].push((i, final_rms));
            } else {
                println!(
                    "{:<3} {:<14} {strategy}: {}",
                    i + 1,
                    scene.part.name(),
                    run.outcome
                );
            }
        }
    }
    for (k, name) in ["Look and Move", "Neural Net"].iter().enumerate() {
        let cup_errors: Vec<f64> = single[k]
            .iter()
            .filter(|(i, _)| *i < 8)
            .map(|p| p.1)
            .collect();
        let other: Vec<f64> = single[k]
            .iter()
            .filter(|(i, _)| *i >= 8)
            .map(|p| p.1)
            .collect();
        println!(
            "mean {:<14} cups {:>6.2} px   other targets {:>6.2} px",
            name,
            cup_errors.iter().sum::<f64>() / cup_errors.len().max(1) as f64,
            other.iter().sum::<f64>() / other.len().max(1) as f64
        );
    }

    for (gains_name, make) in [
        (
            "Table 1 gains (scaled)",
            &thesis as &dyn Fn(Strategy) -> Positioner,
        ),
        ("tuned per-strategy gains", &positioner),
    ] {
        println!();
        println!("Tables 4 and 5: servoing to ±5 px on u, v, w, {gains_name}");
        println!(
            "{:<3} {:<14} {:<22} {:>8} {:>8} {:>6} {:>7}",
            "#", "target", "algorithm", "initial", "final", "iter", "time s"
        );
        let mut table4: Vec<Vec<(f64, usize)>> = vec![Vec::new(); 3];
        let plots = [
            (0usize, "fig22_24_cup"),
            (1, "fig25_27_cup"),
            (10, "fig28_30_elbow"),
        ];
        for (i, scene) in trials.iter().enumerate() {
            let mut series = Vec::new();
            for (k, strategy) in Strategy::ALL.into_iter().enumerate() {
                let mut frames = Vec::new();
                let run = run_scene(&cell, &mut rig, &make(strategy), scene, Some(&mut frames))?;
                let (initial, final_rms) = rms(&run);
                println!(
                    "{:<3} {:<14} {:<22} {:>8.2} {:>8.2} {:>6} {:>7.2}{}",
                    i + 1,
                    scene.part.name(),
                    strategy.name(),
                    initial,
                    final_rms,
                    run.iterations(),
                    run.elapsed_s,
                    if run.is_converged() {
                        String::new()
                    } else {
                        format!("  {}", run.outcome)
                    },
                );
                if run.is_converged() {
                    table4[k].push((final_rms, run.iterations()));
                }
                series.push(plot::Series {
                    name: strategy.name().to_string(),
                    points: run
                        .trace
                        .rms_history()
                        .into_iter()
                        .enumerate()
                        .map(|(n, e)| (n as f64, e))
                        .collect(),
                });
                if i == 0 {
                    let name = [
                        "fig31_visual_servo",
                        "fig32_linear_hybrid",
                        "fig33_neural_hybrid",
                    ][k];
                    frame_strip(&frames)
                        .save(args.out.join(format!("{name}_{}.png", tag(gains_name))))?;
                }
            }
            if let Some((_, name)) = plots.iter().find(|(n, _)| *n == i) {
                plot::line_chart(
                    &args.out.join(format!("{name}_{}.png", tag(gains_name))),
                    &format!(
                        "RMS error per iteration: {} (trial {}), {gains_name}",
                        scene.part.name(),
                        i + 1
                    ),
                    "iteration",
                    "RMS error (px)",
                    &series,
                    false,
                )?;
            }
        }
        for (k, strategy) in Strategy::ALL.into_iter().enumerate() {
            let n = table4[k].len().max(1) as f64;
            println!(
                "mean {:<22} final {:>5.2} px  iterations {:>5.2}  ({} of {} converged)",
                strategy.name(),
                table4[k].iter().map(|p| p.0).sum::<f64>() / n,
                table4[k].iter().map(|p| p.1 as f64).sum::<f64>() / n,
                table4[k].len(),
                trials.len()
            );
        }
    }

    // 4. Random starts.
    let all_parts = [
        LibraryPart::GoodCup,
        LibraryPart::DentedCup,
        LibraryPart::CrushedCup,
        LibraryPart::OvalCup,
        LibraryPart::BackingPlate,
        LibraryPart::Elbow,
        LibraryPart::Plug,
    ];
    let mut summaries: Vec<Summary> = Strategy::ALL.into_iter().map(Summary::new).collect();
    let mut thesis_summaries: Vec<Summary> = Strategy::ALL.into_iter().map(Summary::new).collect();
    let mut wide_count = 0;
    let progress = ProgressBar::new(args.starts as u64).with_message("random starts");
    for n in 0..args.starts {
        progress.inc(1);
        let wide = n % 5 == 4;
        wide_count += usize::from(wide);
        let scene = random_scene(&mut rng, &all_parts, wide, &cell, &mut rig, &base)?;
        for (k, strategy) in Strategy::ALL.into_iter().enumerate() {
            let p = positioner(strategy);
            let run = run_scene(&cell, &mut rig, &p, &scene, None)?;
            summaries[k].add(&run, &p.config.envelope);
            let p = thesis(strategy);
            let run = run_scene(&cell, &mut rig, &p, &scene, None)?;
            thesis_summaries[k].add(&run, &p.config.envelope);
        }
    }
    progress.finish_and_clear();
    println!();
    println!(
        "{} random starts (seed {}; {} drawn from a wider region than the training boxes)",
        args.starts, args.seed, wide_count
    );
    println!(
        "{:<22} {:>7} {:>6} {:>6} {:>4} {:>8} {:>8} {:>7}   {:>3} {:>3}   outcomes",
        "algorithm",
        "success",
        "median",
        "mean",
        "max",
        "mean err",
        "max err",
        "mean s",
        "fb",
        "out"
    );
    println!("tuned per-strategy gains:");
    for s in &summaries {
        s.print();
    }
    println!("Table 1 gains (scaled):");
    for s in &thesis_summaries {
        s.print();
    }
    println!(
        "(iterations, error and time over converged runs; fb: neural fell back to linear; out: ended outside the envelope)"
    );
    println!("plots and frame sequences in {}", display(&args.out));
    Ok(())
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

/// A file-name tag for a gain set.
fn tag(gains_name: &str) -> &'static str {
    if gains_name.starts_with("Table") {
        "table1"
    } else {
        "tuned"
    }
}
