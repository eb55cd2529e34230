//! The Cornell grasping benchmark: find the object in each real RGB-D scene,
//! plan a grasp on its boundary image, and score it with the standard
//! rectangle metric.
//!
//! ```text
//! cargo run --release --example cornell -- DIR [--rgb-only] \
//!     [--background auto|global|adaptive|colour|depth|colour-depth] \
//!     [--planner early-stop|all-levels|refine|exhaustive] [--out OVERLAYS] [--json]
//! ```
//!
//! `DIR` holds the scenes as the Cornell Grasping Dataset ships them:
//! `pcdNNNNr.png` (the photo), `pcdNNNNd.tiff` (float depth in metres,
//! registered), `pcdNNNNcpos.txt` (hand-labelled good grasp rectangles).
//! The data set is not in this repository; pass its folder.
//!
//! Per scene: `vgr_vision::find_part` with the default `SceneConfig`
//! (colour and depth, or colour alone with `--rgb-only`; `--background`
//! picks one model with its defaults, the adaptive one as Sauvola, k 0.3,
//! an 81 px window) → `fill_holes` →
//! `boundary_image` → `vgr_grasp::plan_grasp` with the one gripper below →
//! the grasp as a rectangle → correct when within 30° of a positive
//! rectangle with a Jaccard index above 0.25. Top-5: any of the first five
//! ranked grasps is correct. Segmentation is right when some positive
//! rectangle's centre lies inside the part's mask.
//!
//! **The gripper** is fixed for the whole data set, from the statistics of
//! the labelled rectangles of the development scenes (166 positive
//! rectangles of 33 scenes): it opens to 62 px, the 90th percentile of their
//! length along the closing direction (so it spans nine grasps in ten that
//! people labelled); its fingers are 24 px across the grasp axis, the median
//! jaw-plate side, and 6 px along it. The jaws pre-shape before they close
//! (`PlannerConfig::approach_clearance` of one finger depth): they descend
//! opened to the contact width plus 6 px each side (at most 62 px), as a
//! parallel gripper that is told the part's width does; the collision
//! check places the fingers there. **The rectangle** of a grasp is that
//! approach opening (`Grasp::opening`) long along the closing direction,
//! half of it high (GG-CNN's convention).
//!
//! `--out DIR` writes one overlay PNG per scene: the photo, the part's
//! outline (yellow), the positive rectangles (green), the predicted one (blue
//! when correct, red when not), and `NAME-foreground.png`, the cleaned
//! foreground the part was chosen from. `--json` prints one JSON object:
//! `{"scenes", "top1", "top5", "segmentation_ok", "median_ms"}`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::draw_line_segment_mut;
use vgr_grasp::benchmark::{CornellCriterion, GraspRectangle, parse_cornell_rectangles};
use vgr_grasp::{Grasp, Gripper, PlannerConfig, plan_grasp};
use vgr_vision::{
    AdaptiveMethod, Background, ColourModel, DepthImage, DepthModel, Scene, SceneConfig,
    ShellParams, ThresholdLevel, boundary_image, fill_holes, find_part,
};

/// The data set's gripper (see the module docs for how it was chosen).
const GRIPPER: Gripper = Gripper {
    min_opening: 4.0,
    max_opening: 62.0,
    finger_width: 24.0,
    finger_depth: 6.0,
};

/// Which planner mode plans each scene.
#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum Planner {
    /// `plan_grasp` with the thesis' early stop (the default config).
    EarlyStop,
    /// `plan_grasp` through every level.
    AllLevels,
    /// `plan_grasp` with early stop and the refinement.
    Refine,
    /// `plan_exhaustive`, the reference.
    Exhaustive,
}

/// The background model, as the command line names it.
#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum BackgroundArg {
    /// Picked from the inputs the scene has.
    Auto,
    /// One Otsu level for the whole image.
    Global,
    /// Sauvola's local threshold.
    Adaptive,
    /// Chromaticity and brightness against the table colour.
    Colour,
    /// Height above the table plane from the depth image.
    Depth,
    /// Colour and depth together.
    ColourDepth,
}

impl BackgroundArg {
    fn model(self) -> Background {
        match self {
            BackgroundArg::Auto => Background::Auto,
            BackgroundArg::Global => Background::Global {
                level: ThresholdLevel::Otsu,
                polarity: None,
            },
            BackgroundArg::Adaptive => Background::Adaptive {
                method: AdaptiveMethod::Sauvola { k: 0.3 },
                radius: 40,
                offset: 0.0,
                polarity: None,
            },
            BackgroundArg::Colour => Background::Colour(ColourModel::default()),
            BackgroundArg::Depth => Background::Depth(DepthModel::default()),
            BackgroundArg::ColourDepth => Background::ColourDepth {
                colour: ColourModel::default(),
                depth: DepthModel::default(),
            },
        }
    }
}

/// The part finder and the grasp planner on a Cornell grasping folder,
/// scored against its positive rectangles.
#[derive(clap::Parser)]
#[command(version, about)]
struct Args {
    /// The folder of pcdNNNNr.png, pcdNNNNd.tiff and pcdNNNNcpos.txt files.
    dir: PathBuf,
    /// Use the colour photo only, not the depth image.
    #[arg(long)]
    rgb_only: bool,
    /// The background model.
    #[arg(long, value_enum, default_value = "auto")]
    background: BackgroundArg,
    /// The planner mode.
    #[arg(long, value_enum, default_value = "early-stop")]
    planner: Planner,
    /// Write an overlay per scene into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// One scene's result.
struct SceneResult {
    name: String,
    found: bool,
    segmentation_ok: bool,
    top1: bool,
    top5: bool,
    angle_error_deg: Option<f64>,
    best_jaccard: Option<f64>,
    why: String,
    ms: f64,
}

fn main() -> ExitCode {
    let args = <Args as clap::Parser>::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut scenes: Vec<String> = std::fs::read_dir(&args.dir)
        .map_err(|e| format!("{}: {e}", args.dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_suffix("r.png").map(str::to_owned)
        })
        .collect();
    scenes.sort();
    if scenes.is_empty() {
        return Err(format!("{}: no pcdNNNNr.png scenes", args.dir.display()).into());
    }
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out)?;
    }
    let mut results = Vec::new();
    for stem in &scenes {
        let result = run_scene(&args.dir, stem, args)?;
        if !args.json {
            println!(
                "{:<10} {:>5} {:>6} {:>7} {:>7} {:>5} {:>5} {:>6.2}  {}",
                result.name,
                yes(result.found),
                yes(result.segmentation_ok),
                result
                    .angle_error_deg
                    .map_or("-".into(), |a| format!("{a:.1}")),
                result
                    .best_jaccard
                    .map_or("-".into(), |j| format!("{j:.2}")),
                yes(result.top1),
                yes(result.top5),
                result.ms,
                result.why
            );
        }
        results.push(result);
    }
    let n = results.len() as f64;
    let fraction = |f: fn(&SceneResult) -> bool| results.iter().filter(|r| f(r)).count() as f64 / n;
    let mut times: Vec<f64> = results.iter().map(|r| r.ms).collect();
    times.sort_by(f64::total_cmp);
    let median_ms = times[times.len() / 2];
    let summary = serde_json::json!({
        "scenes": results.len(),
        "top1": fraction(|r| r.top1),
        "top5": fraction(|r| r.top5),
        "segmentation_ok": fraction(|r| r.segmentation_ok),
        "median_ms": median_ms,
    });
    if args.json {
        println!("{summary}");
    } else {
        println!(
            "\n{} scenes ({}, background {:?}): top-1 {:.1} %, top-5 {:.1} %, segmentation {:.1} %, found {:.1} %, median {:.2} ms per scene (find_part + boundary image + plan)",
            results.len(),
            if args.rgb_only { "RGB" } else { "RGB-D" },
            args.background.model(),
            100.0 * fraction(|r| r.top1),
            100.0 * fraction(|r| r.top5),
            100.0 * fraction(|r| r.segmentation_ok),
            100.0 * fraction(|r| r.found),
            median_ms
        );
    }
    Ok(())
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn run_scene(
    dir: &Path,
    stem: &str,
    args: &Args,
) -> Result<SceneResult, Box<dyn std::error::Error>> {
    let photo = image::open(dir.join(format!("{stem}r.png")))?.to_rgb8();
    let positives = parse_cornell_rectangles(&std::fs::read_to_string(
        dir.join(format!("{stem}cpos.txt")),
    )?)?;
    let depth = if args.rgb_only {
        None
    } else {
        Some(read_depth(&dir.join(format!("{stem}d.tiff")))?)
    };
    let mut scene = Scene::rgb(&photo);
    if let Some(d) = &depth {
        scene = scene.with_depth(d);
    }
    let mut result = SceneResult {
        name: stem.to_string(),
        found: false,
        segmentation_ok: false,
        top1: false,
        top5: false,
        angle_error_deg: None,
        best_jaccard: None,
        why: String::new(),
        ms: 0.0,
    };
    let start = Instant::now();
    let config = SceneConfig {
        background: args.background.model(),
        ..SceneConfig::default()
    };
    let part = match find_part(&scene, &config) {
        Ok(p) => p,
        Err(e) => {
            result.ms = start.elapsed().as_secs_f64() * 1e3;
            result.why = format!("no part: {e}");
            return Ok(result);
        }
    };
    if let Some(out) = &args.out {
        part.foreground
            .save(out.join(format!("{stem}-foreground.png")))?;
    }
    let mask = fill_holes(&part.mask);
    let report = boundary_image(&mask, &ShellParams::default())
        .map_err(|e| e.to_string())
        .and_then(|b| {
            let centroid = part.blob.centroid;
            let config = planner_config(args.planner);
            match args.planner {
                Planner::Exhaustive => vgr_grasp::plan_exhaustive(&b, centroid, &GRIPPER, &config),
                _ => plan_grasp(&b, centroid, &GRIPPER, &config),
            }
            .map_err(|e| e.to_string())
        });
    result.ms = start.elapsed().as_secs_f64() * 1e3;
    result.found = true;
    result.segmentation_ok = positives.iter().any(|p| {
        let (x, y) = (p.center.0.round(), p.center.1.round());
        x >= 0.0
            && y >= 0.0
            && mask
                .get_pixel_checked(x as u32, y as u32)
                .is_some_and(|v| v[0] != 0)
    });
    let criterion = CornellCriterion::default();
    let mut predicted = None;
    match report {
        Err(e) => result.why = format!("plan failed: {e}"),
        Ok(report) if report.ranked.is_empty() => {
            let mut rejected = vgr_grasp::Rejections::default();
            for level in &report.levels {
                rejected.merge(&level.rejections);
            }
            result.why = format!(
                "no acceptable grasp (best cost {}; rejected: {} curvature, {} no opposite, {} too wide, {} too narrow, {} collision)",
                report
                    .best
                    .as_ref()
                    .map_or("-".into(), |g| format!("{:.2}", g.cost)),
                rejected.curvature,
                rejected.no_opposite,
                rejected.too_wide,
                rejected.too_narrow,
                rejected.collision
            );
        }
        Ok(report) => {
            let rects: Vec<GraspRectangle> = report
                .ranked
                .iter()
                .take(5)
                .filter_map(|g| rectangle(g).ok())
                .collect();
            if let Some(first) = rects.first() {
                result.top1 = criterion.is_correct(first, &positives);
                result.angle_error_deg = positives
                    .iter()
                    .map(|p| first.angle_difference(p).to_degrees())
                    .min_by(f64::total_cmp);
                result.best_jaccard = positives
                    .iter()
                    .filter(|p| first.angle_difference(p) <= criterion.max_angle)
                    .map(|p| first.jaccard(p))
                    .max_by(f64::total_cmp);
                predicted = Some(*first);
            }
            result.top5 = rects.iter().any(|r| criterion.is_correct(r, &positives));
            if !result.top1 {
                result.why = if !result.segmentation_ok {
                    "wrong segment".into()
                } else if result.best_jaccard.is_none() {
                    "angle".into()
                } else {
                    "overlap".into()
                };
            }
        }
    }
    if let Some(out) = &args.out {
        let overlay = draw_overlay(&photo, &mask, &positives, predicted, result.top1);
        overlay.save(out.join(format!("{stem}.png")))?;
    }
    Ok(result)
}

/// The grasp's rectangle, of the opening the jaws approach with.
fn rectangle(grasp: &Grasp) -> Result<GraspRectangle, vgr_grasp::benchmark::BenchmarkError> {
    GraspRectangle::from_grasp(grasp, grasp.opening)
}

/// The planner configuration of a mode: the jaws pre-shape to a finger depth
/// past each contact (see the module docs).
fn planner_config(planner: Planner) -> PlannerConfig {
    PlannerConfig {
        approach_clearance: Some(GRIPPER.finger_depth),
        early_stop: planner != Planner::AllLevels,
        refine: planner == Planner::Refine,
        record_samples: false,
        ..PlannerConfig::default()
    }
}

/// A single-channel 32-bit float TIFF as a depth image.
fn read_depth(path: &Path) -> Result<DepthImage, Box<dyn std::error::Error>> {
    let file = std::io::BufReader::new(std::fs::File::open(path)?);
    let mut decoder = tiff::decoder::Decoder::new(file)?;
    let (w, h) = decoder.dimensions()?;
    let values = match decoder.read_image()? {
        tiff::decoder::DecodingResult::F32(v) => v,
        tiff::decoder::DecodingResult::F64(v) => v.into_iter().map(|d| d as f32).collect(),
        _ => return Err(format!("{}: not a float depth image", path.display()).into()),
    };
    DepthImage::from_raw(w, h, values)
        .ok_or_else(|| format!("{}: not a single-channel image", path.display()).into())
}

fn draw_overlay(
    photo: &RgbImage,
    mask: &GrayImage,
    positives: &[GraspRectangle],
    predicted: Option<GraspRectangle>,
    correct: bool,
) -> RgbImage {
    let mut out = photo.clone();
    let (w, h) = mask.dimensions();
    for y in 0..h {
        for x in 0..w {
            let on = mask.get_pixel(x, y)[0] != 0;
            let edge = on
                && [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .any(|(dx, dy)| {
                        let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                        nx < 0
                            || ny < 0
                            || nx >= i64::from(w)
                            || ny >= i64::from(h)
                            || mask.get_pixel(nx as u32, ny as u32)[0] == 0
                    });
            if edge {
                out.put_pixel(x, y, Rgb([255, 220, 0]));
            }
        }
    }
    let mut draw = |r: &GraspRectangle, colour: Rgb<u8>| {
        let c = r.corners();
        for i in 0..4 {
            let (a, b) = (c[i], c[(i + 1) % 4]);
            draw_line_segment_mut(
                &mut out,
                (a.0 as f32, a.1 as f32),
                (b.0 as f32, b.1 as f32),
                colour,
            );
        }
    };
    for p in positives {
        draw(p, Rgb([0, 200, 0]));
    }
    if let Some(r) = predicted {
        draw(
            &r,
            if correct {
                Rgb([0, 80, 255])
            } else {
                Rgb([230, 0, 0])
            },
        );
    }
    out
}
