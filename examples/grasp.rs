//! Plan a grasp on a picture of one part.
//!
//! ```text
//! cargo run --release --example grasp -- IMAGE.png [--dark-on-light | --bright-on-dark] \
//!     [--allow-border] [--opening MIN MAX] [--out overlay.png] [--json]
//! ```
//!
//! Finds the part with `vgr_vision::find_part` and
//! `SceneConfig::plain_background`: Otsu threshold, the largest blob that
//! does not touch the image border (in a photo the table or the lit
//! background around the parts is one huge blob touching the edges) or, if
//! every blob touches it, the largest one; `--allow-border` always takes the
//! largest. Without a polarity flag the polarity is the one that makes most
//! of the image border background, or the other if only that one shows a
//! part away from the border. Then it builds the boundary image, plans, and
//! prints the
//! grasp: contacts, angle, width, cost, level, force closure and planning
//! time. Without `--opening` the gripper is scaled to the part (opening 1.3 ×
//! the minor axis of its equivalent ellipse, fingers 6 % of its larger side).
//! `--out` writes an overlay: every sampled candidate (grey: rejected for curvature, orange:
//! width, red: collision, no opposite point or no force closure, yellow:
//! costlier than `accept_cost`, green: evaluated), the chosen
//! grasp in blue and the open fingers' footprints. `--json` prints the whole
//! `PlanReport` (without samples) as one JSON object.

#[path = "support/cli.rs"]
mod cli;

use cli::PolarityArgs;

use std::process::ExitCode;
use std::time::Instant;

use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::{draw_filled_circle_mut, draw_line_segment_mut};
use vgr_grasp::{Grasp, Gripper, PlanReport, PlannerConfig, Rejection, plan_grasp};
use vgr_vision::{Scene, SceneConfig, ShellParams, boundary_image, find_part};

/// Plans a two-finger grasp on the part in one image and draws it.
#[derive(Debug, clap::Parser)]
#[command(version, about)]
struct Args {
    /// The image (PNG).
    image: String,
    #[command(flatten)]
    polarity: PolarityArgs,
    /// Accept a part that touches the image border.
    #[arg(long)]
    allow_border: bool,
    /// The gripper's smallest and largest opening, px.
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"])]
    opening: Option<Vec<f64>>,
    /// Write the overlay here.
    #[arg(long)]
    out: Option<String>,
    /// Print the plan as JSON.
    #[arg(long)]
    json: bool,
}

fn run() -> Result<(), String> {
    let args = <Args as clap::Parser>::parse();
    let gray = image::open(&args.image)
        .map_err(|e| format!("{}: {e}", args.image))?
        .to_luma8();
    // The largest blob off the image border (in a photo the table or the
    // lit background is one huge blob touching the edges); if every blob
    // touches it, the largest of all.
    let mut config = SceneConfig::plain_background(args.polarity.polarity());
    config.choice.allow_border = args.allow_border;
    let scene = Scene::gray(&gray);
    let target = find_part(&scene, &config)
        .or_else(|_| {
            config.choice.allow_border = true;
            find_part(&scene, &config)
        })
        .map_err(|e| format!("no target: {e}"))?;
    eprintln!("note: {:?}", target.model);
    if target.blob.touches_border {
        eprintln!("warning: the target touches the image border: it may be clipped");
    }
    let mask = target.mask.clone();
    let shell = boundary_image(&mask, &ShellParams::default()).map_err(|e| e.to_string())?;
    let b = target.blob.bbox;
    let big = f64::from(b.width().max(b.height()));
    let finger = (0.06 * big).max(4.0);
    // The part's narrowest way across is about its equivalent ellipse's minor
    // axis 2b (a disc: its diameter; a bar of thickness t: 1.15 t), so a jaw
    // 30 % wider fits any part across its narrow side whatever its shape.
    let narrow = 2.0 * target.blob.axes().1;
    let gripper = match args.opening.as_deref() {
        // clap takes exactly two values for --opening.
        Some(&[min, max]) => Gripper::new(min, max, finger, finger),
        _ => Gripper::new(3.0, (1.3 * narrow).clamp(8.0, big * 1.5), finger, finger),
    };
    let config = PlannerConfig::default();
    let start = Instant::now();
    let mut report =
        plan_grasp(&shell, target.blob.centroid, &gripper, &config).map_err(|e| e.to_string())?;
    let elapsed = start.elapsed();
    if let Some(out) = &args.out {
        overlay(&gray, &report, &gripper)
            .save(out)
            .map_err(|e| format!("{out}: {e}"))?;
    }
    if args.json {
        report.samples.clear();
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "target: centroid ({:.1}, {:.1}), area {} px; gripper opening {:.1}..{:.1} px, fingers {:.1}×{:.1} px",
        target.blob.centroid.0,
        target.blob.centroid.1,
        target.blob.area,
        gripper.min_opening,
        gripper.max_opening,
        gripper.finger_width,
        gripper.finger_depth
    );
    match report.grasp {
        Some(g) => print_grasp(&g),
        None => println!(
            "no acceptable grasp; mostly {:?}; rejections {:?}; best {:?}",
            report.rejections().dominant(),
            report.rejections(),
            report.best.map(|g| g.cost)
        ),
    }
    println!(
        "planned in {:.1} µs over {} level(s), {} candidates, {} alternative(s)",
        elapsed.as_secs_f64() * 1e6,
        report.final_level(),
        report.candidates(),
        report.ranked.len().saturating_sub(1)
    );
    Ok(())
}

fn print_grasp(g: &Grasp) {
    println!(
        "grasp: p1 ({:.0}, {:.0}) p2 ({:.0}, {:.0}) centre ({:.1}, {:.1}) angle {:.1}° width {:.1} px",
        g.p1.0,
        g.p1.1,
        g.p2.0,
        g.p2.1,
        g.center.0,
        g.center.1,
        g.angle.to_degrees(),
        g.width
    );
    println!(
        "       cost {:.3} (curvature {:.3} rad, parallelism {:.1}°, centre distance {:.1} px), level {}, force closure {}",
        g.cost,
        g.curvature,
        g.parallelism.to_degrees(),
        g.center_distance,
        g.level,
        g.force_closure
    );
}

fn overlay(gray: &GrayImage, report: &PlanReport, gripper: &Gripper) -> RgbImage {
    let mut img = RgbImage::from_fn(gray.width(), gray.height(), |x, y| {
        let g = gray.get_pixel(x, y)[0] / 2 + 64;
        Rgb([g, g, g])
    });
    let f = |p: (f64, f64)| (p.0 as f32, p.1 as f32);
    for s in &report.samples {
        let colour = match s.rejection {
            Some(Rejection::Curvature) => Rgb([150, 150, 150]),
            Some(Rejection::TooWide | Rejection::TooNarrow) => Rgb([255, 160, 0]),
            Some(
                Rejection::Collision
                | Rejection::Neighbour
                | Rejection::NoOpposite
                | Rejection::NoForceClosure,
            ) => Rgb([230, 40, 40]),
            Some(Rejection::AboveAcceptCost) => Rgb([200, 200, 60]),
            None => Rgb([60, 200, 60]),
        };
        if let Some(p2) = s.p2 {
            draw_line_segment_mut(&mut img, f(s.p1), f(p2), colour);
        }
        draw_filled_circle_mut(&mut img, (s.p1.0 as i32, s.p1.1 as i32), 1, colour);
    }
    if let Some(g) = report.grasp {
        let blue = Rgb([40, 90, 255]);
        for o in [-1.0f32, 0.0, 1.0] {
            let n = (-(g.angle.sin() as f32) * o, g.angle.cos() as f32 * o);
            draw_line_segment_mut(
                &mut img,
                (g.p1.0 as f32 + n.0, g.p1.1 as f32 + n.1),
                (g.p2.0 as f32 + n.0, g.p2.1 as f32 + n.1),
                blue,
            );
        }
        // The open fingers' footprints.
        for c in g.finger_footprints(gripper) {
            for i in 0..4 {
                draw_line_segment_mut(&mut img, f(c[i]), f(c[(i + 1) % 4]), Rgb([255, 255, 0]));
            }
        }
    }
    img
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("grasp: {e}");
            ExitCode::FAILURE
        }
    }
}
