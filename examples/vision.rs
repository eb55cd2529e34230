//! Finds the target in a PNG and shows the two panels of the thesis' Fig. 4:
//! the blob with its bounding box, centroid and inertial axis, and the
//! boundary image whose shell carries the surface-normal orientation.
//!
//! ```text
//! cargo run --release --example vision -- IMAGE.png [--dark-on-light | --bright-on-dark]
//!     [--allow-border] [--out FILE.png] [--json] [--level N] [--max-area N]
//! ```
//!
//! Without `--level` and `--max-area` the part is chosen as the grasp example
//! chooses it (`vgr_vision::find_part` with `SceneConfig::plain_background`):
//! Otsu level, the polarity that makes most of the image border background
//! (unless a polarity flag is given), and the largest blob that does not
//! touch the border (`--allow-border`: the largest of all). With `--level`
//! or `--max-area`, the thesis' `find_target` runs with exactly those
//! settings (bright on dark unless `--dark-on-light`).

#[path = "support/cli.rs"]
mod cli;

use cli::PolarityArgs;

use std::process::ExitCode;

use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;
use serde::Serialize;
use vgr_vision::{
    BlobFilter, BoundaryImage, ModelUsed, Polarity, Scene, SceneConfig, ShellParams, Target,
    TargetConfig, ThresholdLevel, boundary_image, find_part, find_target,
};

/// The vision front end on one image: the part, its features, the boundary image.
#[derive(Debug, clap::Parser)]
#[command(version, about)]
struct Args {
    /// The image (PNG).
    input: String,
    #[command(flatten)]
    polarity: PolarityArgs,
    /// Accept a part that touches the image border.
    #[arg(long)]
    allow_border: bool,
    /// Write the annotated picture here.
    #[arg(long)]
    out: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// A fixed threshold level instead of Otsu's (with the classic target
    /// finder; without it and `--max-area`, the automatic part choice).
    #[arg(long)]
    level: Option<u8>,
    /// The largest blob area accepted, px (with the classic target finder).
    #[arg(long)]
    max_area: Option<u64>,
}

/// The JSON report: the target (with its blob) and the derived measures.
#[derive(Serialize)]
struct Report<'a> {
    target: &'a Target,
    compactness: f64,
    circularity: f64,
    squareness: f64,
    semi_axes: (f64, f64),
    boundary_pixels: usize,
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vision: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = <Args as clap::Parser>::parse();
    let polarity = args.polarity.polarity();
    let image = image::open(&args.input)
        .map_err(|e| format!("{}: {e}", args.input))?
        .to_luma8();
    let target = if args.level.is_none() && args.max_area.is_none() {
        let mut config = SceneConfig::plain_background(polarity);
        config.choice.allow_border = args.allow_border;
        let scene = Scene::gray(&image);
        let part = find_part(&scene, &config).or_else(|_| {
            config.choice.allow_border = true;
            find_part(&scene, &config)
        })?;
        let ModelUsed::Global { level, polarity } = part.model else {
            return Err(format!("unexpected model {:?}", part.model).into());
        };
        Target {
            blob: part.blob,
            level,
            polarity,
            candidates: part
                .candidates
                .iter()
                .filter(|c| c.skipped.is_none())
                .count(),
            blobs: part.candidates.len(),
        }
    } else {
        let config = TargetConfig {
            polarity: polarity.unwrap_or(Polarity::BrightOnDark),
            level: args
                .level
                .map_or(ThresholdLevel::Otsu, ThresholdLevel::Fixed),
            filter: BlobFilter {
                max_area: args.max_area.unwrap_or(u64::MAX),
                ..BlobFilter::default()
            },
            ..TargetConfig::default()
        };
        find_target(&image, &config)?
    };
    let mask = target.mask(&image)?;
    let shell = boundary_image(&mask, &ShellParams::default())?;
    let blob = &target.blob;
    let boundary_pixels = shell
        .as_image()
        .pixels()
        .filter(|p| (1..=254).contains(&p[0]))
        .count();

    if args.json {
        let report = Report {
            target: &target,
            compactness: blob.compactness(),
            circularity: blob.circularity(),
            squareness: blob.squareness(),
            semi_axes: blob.axes(),
            boundary_pixels,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let b = blob.bbox;
        println!(
            "{}: {}×{}, threshold {} ({:?})",
            args.input,
            image.width(),
            image.height(),
            target.level,
            target.polarity
        );
        println!(
            "  blobs {} (passing the filter {})",
            target.blobs, target.candidates
        );
        println!("  area              {} px", blob.area);
        println!(
            "  perimeter         {} boundary px, contour length {:.1} px",
            blob.perimeter, blob.perimeter_length
        );
        println!(
            "  centroid          ({:.2}, {:.2})",
            blob.centroid.0, blob.centroid.1
        );
        println!("  inertial angle    {:.2}°", blob.orientation.to_degrees());
        println!(
            "  bounding box      left {} right {} top {} bottom {}",
            b.left, b.right, b.top, b.bottom
        );
        println!(
            "  compactness       {:.3} (circularity {:.3}, squareness {:.3})",
            blob.compactness(),
            blob.circularity(),
            blob.squareness()
        );
        println!("  touches border    {}", blob.touches_border);
        println!("  boundary image    {boundary_pixels} shell pixels");
    }

    if let Some(out) = args.out {
        let panels = figure_4(&image, &mask, &target, &shell);
        panels.save(&out).map_err(|e| format!("{out}: {e}"))?;
        if !args.json {
            println!("  wrote {out}");
        }
    }
    Ok(())
}

/// Left: the frame with the blob tinted, its bounding box, centroid and
/// major axis. Right: the boundary image, the shell coloured by normal
/// orientation (hue 0..π).
fn figure_4(
    image: &GrayImage,
    mask: &GrayImage,
    target: &Target,
    shell: &BoundaryImage,
) -> RgbImage {
    let (w, h) = image.dimensions();
    let mut out = RgbImage::new(2 * w, h);
    for (x, y, p) in image.enumerate_pixels() {
        let g = p[0];
        let on = mask.get_pixel(x, y)[0] != 0;
        out.put_pixel(
            x,
            y,
            if on {
                Rgb([g / 3, g / 2 + 100, g / 3])
            } else {
                Rgb([g, g, g])
            },
        );
        let level = shell.as_image().get_pixel(x, y)[0];
        let colour = match level {
            0 => Rgb([0, 0, 0]),
            255 => Rgb([255, 255, 255]),
            l => hue(f32::from(l - 1) / 254.0),
        };
        out.put_pixel(w + x, y, colour);
    }
    let blob = &target.blob;
    let b = blob.bbox;
    let rect = Rect::at(b.left as i32, b.top as i32).of_size(b.width(), b.height());
    draw_hollow_rect_mut(&mut out, rect, Rgb([255, 40, 40]));
    let (cx, cy) = (blob.centroid.0 as f32, blob.centroid.1 as f32);
    let (major, _) = blob.axes();
    let (s, c) = (blob.orientation as f32).sin_cos();
    let half = major as f32;
    draw_line_segment_mut(
        &mut out,
        (cx - c * half, cy - s * half),
        (cx + c * half, cy + s * half),
        Rgb([40, 120, 255]),
    );
    draw_cross_mut(
        &mut out,
        Rgb([255, 220, 0]),
        cx.round() as i32,
        cy.round() as i32,
    );
    out
}

/// A saturated colour for `t` in [0, 1) around the hue circle.
fn hue(t: f32) -> Rgb<u8> {
    let h = t * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    Rgb([(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8])
}
