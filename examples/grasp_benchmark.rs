//! Grasp quality and planning time per planner mode on a folder of
//! silhouettes, against the exhaustive reference, with every returned grasp
//! audited by `vgr_grasp::verify_grasp`.
//!
//! ```text
//! cargo run --release --example grasp_benchmark -- DIR [--pad N] [--json]
//! ```
//!
//! Every PNG in `DIR` (a binary silhouette, either polarity; MPEG-7 shapes
//! are cropped tight, so each is padded by `--pad` px of background, default
//! 16) is isolated with `SceneConfig::plain_background`, its boundary image
//! built, and planned with each mode. The gripper is sized to the part as
//! the `grasp` example does: it opens from 3 px to 1.3 × the minor axis of
//! the part's equivalent ellipse (at least 8 px, at most 1.5 × its larger
//! side), fingers 6 % of its larger side (at least 4 px). Times are the
//! fastest of three plans, one core.
//!
//! Per mode: the share of files with a grasp, the median and 90th
//! percentile of its cost over the exhaustive plan's cost (files where both
//! found one), the share within 1.2× of it, the median and 99th percentile
//! time, and the share of returned grasps that pass the audit. `--json`
//! prints one object: `{"modes": {"<mode>": {"found", "median_ratio",
//! "p90_ratio", "within_1_2", "median_us", "p99_us", "audit_pass"}}, "files"}`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use image::{GrayImage, Luma};
use vgr_grasp::{Gripper, PlanReport, PlannerConfig, plan_exhaustive, plan_grasp, verify_grasp};
use vgr_vision::{
    BoundaryImage, Scene, SceneConfig, ShellParams, boundary_image, fill_holes, find_part,
};

/// The modes compared, in print order; the last is the reference.
const MODES: [&str; 4] = ["early-stop", "all-levels", "refine", "exhaustive"];

/// Plans every silhouette of a folder in each planner mode and compares
/// the costs with the exhaustive reference.
#[derive(clap::Parser)]
#[command(version, about)]
struct Args {
    /// A folder of binary silhouettes (PNG), e.g. mpeg7-dev.
    dir: PathBuf,
    /// Background border added around each silhouette, px.
    #[arg(long, default_value_t = 16)]
    pad: u32,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    match run(&<Args as clap::Parser>::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// One plan's outcome.
#[derive(Clone)]
struct Outcome {
    cost: Option<f64>,
    audit_pass: Option<bool>,
    /// The checks that failed, by name.
    failed: Vec<String>,
    us: f64,
}

/// The part of a silhouette file, padded, with its boundary image, centroid
/// and gripper.
struct Shape {
    mask: GrayImage,
    boundary: BoundaryImage,
    centroid: (f64, f64),
    gripper: Gripper,
}

fn load(path: &std::path::Path, pad: u32) -> Result<Shape, String> {
    let gray = image::open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_luma8();
    // Pad with the colour of the image's corner (the background).
    let corner = gray.get_pixel(0, 0)[0];
    let (w, h) = gray.dimensions();
    let padded = GrayImage::from_fn(w + 2 * pad, h + 2 * pad, |x, y| {
        if x < pad || y < pad || x >= w + pad || y >= h + pad {
            Luma([corner])
        } else {
            *gray.get_pixel(x - pad, y - pad)
        }
    });
    let mut config = SceneConfig::plain_background(None);
    config.choice.allow_border = true;
    let part = find_part(&Scene::gray(&padded), &config).map_err(|e| e.to_string())?;
    let mask = fill_holes(&part.mask);
    let boundary = boundary_image(&mask, &ShellParams::default()).map_err(|e| e.to_string())?;
    let b = part.blob.bbox;
    let big = f64::from(b.width().max(b.height()));
    let finger = (0.06 * big).max(4.0);
    let narrow = 2.0 * part.blob.axes().1;
    let gripper = Gripper::new(3.0, (1.3 * narrow).clamp(8.0, big * 1.5), finger, finger);
    Ok(Shape {
        mask,
        boundary,
        centroid: part.blob.centroid,
        gripper,
    })
}

fn plan(shape: &Shape, mode: &str) -> Result<PlanReport, String> {
    // early-stop and all-levels are the thesis' quadtree alone; refine is
    // the default configuration (early stop, then the local refinement).
    let config = PlannerConfig {
        record_samples: false,
        early_stop: mode != "all-levels",
        refine: mode == "refine",
        ..PlannerConfig::default()
    };
    match mode {
        "exhaustive" => plan_exhaustive(&shape.boundary, shape.centroid, &shape.gripper, &config),
        _ => plan_grasp(&shape.boundary, shape.centroid, &shape.gripper, &config),
    }
    .map_err(|e| e.to_string())
}

fn run(args: &Args) -> Result<(), String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(&args.dir)
        .map_err(|e| format!("{}: {e}", args.dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: no PNG files", args.dir.display()));
    }
    let mut outcomes: Vec<Vec<Outcome>> = vec![Vec::new(); MODES.len()];
    let mut used = 0;
    for path in &files {
        let shape = match load(path, args.pad) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("skipped {}: {e}", path.display());
                continue;
            }
        };
        used += 1;
        for (m, mode) in MODES.iter().enumerate() {
            let mut fastest = f64::INFINITY;
            let mut report = None;
            for _ in 0..3 {
                let start = Instant::now();
                let r = plan(&shape, mode)?;
                fastest = fastest.min(start.elapsed().as_secs_f64() * 1e6);
                report = Some(r);
            }
            let grasp = report.and_then(|r| r.grasp);
            let audit = match &grasp {
                Some(g) => Some(
                    verify_grasp(g, &shape.mask, &shape.gripper, &PlannerConfig::default())
                        .map_err(|e| e.to_string())?,
                ),
                None => None,
            };
            outcomes[m].push(Outcome {
                cost: grasp.map(|g| g.cost),
                audit_pass: audit.as_ref().map(|a| a.passed()),
                failed: audit
                    .iter()
                    .flat_map(|a| a.failures().map(|c| format!("{:?}", c.kind)))
                    .collect(),
                us: fastest,
            });
        }
    }
    let reference = &outcomes[MODES.len() - 1];
    let mut modes = serde_json::Map::new();
    if !args.json {
        println!(
            "{:<12} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7}",
            "mode", "found", "med ratio", "p90 ratio", "≤1.2×", "med µs", "p99 µs", "audit"
        );
    }
    for (m, mode) in MODES.iter().enumerate() {
        let o = &outcomes[m];
        let found = o.iter().filter(|x| x.cost.is_some()).count() as f64 / o.len() as f64;
        let mut ratios: Vec<f64> = o
            .iter()
            .zip(reference)
            .filter_map(|(x, r)| match (x.cost, r.cost) {
                // A zero-cost reference: equal is 1, anything else is worse.
                (Some(c), Some(e)) if e <= 1e-12 => {
                    Some(if c <= 1e-12 { 1.0 } else { f64::INFINITY })
                }
                (Some(c), Some(e)) => Some(c / e),
                _ => None,
            })
            .collect();
        ratios.sort_by(f64::total_cmp);
        let within =
            ratios.iter().filter(|&&r| r <= 1.2).count() as f64 / ratios.len().max(1) as f64;
        let mut times: Vec<f64> = o.iter().map(|x| x.us).collect();
        times.sort_by(f64::total_cmp);
        let audited: Vec<bool> = o.iter().filter_map(|x| x.audit_pass).collect();
        let audit = audited.iter().filter(|&&p| p).count() as f64 / audited.len().max(1) as f64;
        let stats = serde_json::json!({
            "found": found,
            "median_ratio": quantile(&ratios, 0.5),
            "p90_ratio": quantile(&ratios, 0.9),
            "within_1_2": within,
            "median_us": quantile(&times, 0.5),
            "p99_us": quantile(&times, 0.99),
            "audit_pass": audit,
        });
        if !args.json {
            println!(
                "{:<12} {:>6.1}% {:>9.3} {:>9.3} {:>8.1}% {:>9.0} {:>9.0} {:>6.1}%",
                mode,
                100.0 * found,
                quantile(&ratios, 0.5),
                quantile(&ratios, 0.9),
                100.0 * within,
                quantile(&times, 0.5),
                quantile(&times, 0.99),
                100.0 * audit
            );
        }
        modes.insert((*mode).to_string(), stats);
        let mut failed: std::collections::BTreeMap<&str, usize> = Default::default();
        for name in o.iter().flat_map(|x| &x.failed) {
            *failed.entry(name).or_default() += 1;
        }
        if !failed.is_empty() {
            eprintln!("{mode}: audit failures {failed:?}");
        }
    }
    if args.json {
        println!("{}", serde_json::json!({ "modes": modes, "files": used }));
    } else {
        println!("{used} files");
    }
    Ok(())
}

/// The `q` quantile of sorted values (nearest rank); NaN when empty.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 * q).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}
