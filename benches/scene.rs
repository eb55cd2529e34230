//! The real-scene part finder (`find_part`) per frame size and per input
//! (RGB-D, RGB, gray), on the synthetic scenes of the vgr-vision tests: a
//! white board with a lighting gradient, carpet round it, a printed part
//! with its shadow, and depth over a curved board with a wall behind it.
//! Beside it: the background models alone, and the square opening against
//! imageproc's (DESIGN.md targets at 640 × 480: RGB-D ≤ 1 ms, gray ≤ 0.3 ms,
//! growing linearly with the pixel count).
//!
//! `cargo bench --bench scene -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use imageproc::distance_transform::Norm;
use vgr_vision::{Scene, SceneConfig, close, find_part, open, scene_foreground, to_gray};

#[path = "support/fastest.rs"]
mod fastest;
#[path = "../vgr-vision/tests/common/scenes.rs"]
mod scenes;

use fastest::fastest_of;

use scenes::{Layout, colour_scene, depth_scene, printed_pale};

/// Depth of a board seen at an angle (scaled to the frame size): falling
/// toward the bottom, dipping toward the centre along each row, a wall at
/// the top.
fn board(w: u32, h: u32) -> impl Fn(f64, f64) -> f64 {
    let (w, h) = (f64::from(w), f64::from(h));
    move |x, y| {
        if y < 0.12 * h {
            1.6
        } else {
            1.45 - 0.58 * y / h + 0.25 * ((x - w / 2.0) / w).powi(2)
        }
    }
}

fn bench(c: &mut Criterion) {
    let config = SceneConfig::default();
    let mut g = c.benchmark_group("find_part");
    for (w, h) in [(640u32, 480u32), (1280, 720), (1920, 1080)] {
        let layout = Layout::standard(w, h);
        let photo = colour_scene(&layout, printed_pale, true);
        let depth = depth_scene(&layout, board(w, h), 0.04, 0.002, |_, _| false);
        // Gray: a dark blue part (a gray level separates it), its shadow.
        let gray = to_gray(
            &colour_scene(&layout, |_, _| [40.0, 60.0, 150.0], true),
            vgr_vision::LumaWeights::Bt601,
        );
        let rgbd = Scene::rgb(&photo).with_depth(&depth);
        let rgb = Scene::rgb(&photo);
        let gray_scene = Scene::gray(&gray);
        for (name, scene) in [("rgbd", &rgbd), ("rgb", &rgb), ("gray", &gray_scene)] {
            let part = find_part(scene, &config).expect("the scene has a part");
            eprintln!(
                "{w}×{h} {name}: part of {} px, model {:?}",
                part.blob.area, part.model
            );
            fastest_of(&format!("find_part {name} {w}×{h}"), 200, || {
                drop(black_box(find_part(scene, &config)))
            });
            g.bench_function(format!("{name} {w}x{h}"), |b| {
                b.iter(|| find_part(black_box(scene), &config))
            });
        }
        if w == 640 {
            g.bench_function("rgbd 640x480: background model only", |b| {
                b.iter(|| scene_foreground(black_box(&rgbd), &config))
            });
            g.bench_function("rgb 640x480: background model only", |b| {
                b.iter(|| scene_foreground(black_box(&rgb), &config))
            });
            let mask = scene_foreground(&rgb, &config).expect("foreground");
            g.bench_function("open r=1 + close r=3 640x480 (vgr)", |b| {
                b.iter(|| close(&open(black_box(&mask), 1), 3))
            });
            g.bench_function("open r=1 + close r=3 640x480 (imageproc, L∞)", |b| {
                b.iter(|| {
                    imageproc::morphology::close(
                        &imageproc::morphology::open(black_box(&mask), Norm::LInf, 1),
                        Norm::LInf,
                        3,
                    )
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
