//! Per-frame vision costs on a 640×480 frame with one part and sensor noise
//! (DESIGN.md targets: `find_target` < 0.3 ms, `boundary_image` < 1 ms), with
//! imageproc's connected components beside the brushfire labelling, and
//! `find_parts` on a tray frame of three touching parts.
//!
//! `cargo bench --bench vision_frame -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use image::{GrayImage, Luma};
use imageproc::region_labelling::{Connectivity, connected_components};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
#[path = "support/fastest.rs"]
mod fastest;
use fastest::fastest_of;

use vgr_vision::{
    BlobFilter, PartsConfig, ShellParams, TargetConfig, ThresholdLevel, boundary_image, fill_holes,
    find_parts, find_target, label_blobs, threshold,
};

/// A bright elliptical part with a notch (about 15 000 px) on a dark table,
/// with a lighting gradient and Gaussian-like sensor noise (σ ≈ 6 levels).
fn frame() -> GrayImage {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (cx, cy, a, b, angle) = (330.0f64, 250.0f64, 95.0f64, 52.0f64, 0.4f64);
    let (s, c) = angle.sin_cos();
    GrayImage::from_fn(640, 480, |x, y| {
        let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
        let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
        let notch = u > 60.0 && v.abs() < 10.0;
        let part = (u / a).powi(2) + (v / b).powi(2) <= 1.0 && !notch;
        let base = if part { 185.0 } else { 55.0 } + 0.03 * f64::from(x);
        let noise: f64 = (0..4).map(|_| rng.random_range(-6.0..6.0)).sum::<f64>() * 0.5;
        Luma([(base + noise).clamp(0.0, 255.0) as u8])
    })
}

/// A tray frame: two cups of 110 px radius touching, and a 40 × 120 px
/// plug standing against the second's rim, bright on a dark table (about
/// 80 000 px of parts in one blob that `find_parts` splits into three).
fn tray_frame() -> GrayImage {
    GrayImage::from_fn(640, 480, |x, y| {
        let (x, y) = (f64::from(x), f64::from(y));
        let cup = |cx: f64, cy: f64| (x - cx).hypot(y - cy) <= 110.0;
        let plug = (461.0..501.0).contains(&x) && (140.0..260.0).contains(&y);
        let part = cup(130.0, 200.0) || cup(350.5, 200.0) || plug;
        Luma([if part { 200 } else { 60 }])
    })
}

fn bench(c: &mut Criterion) {
    let img = frame();
    let config = TargetConfig::default();
    let target = find_target(&img, &config).expect("the frame has a part");
    let mask = target.mask(&img).expect("mask of the target");
    let binary = threshold(&img, target.level);
    let params = ShellParams::default();
    eprintln!(
        "frame: 640×480, part area {} px, {} blobs after thresholding at {}",
        target.blob.area, target.blobs, target.level
    );

    let fixed = TargetConfig {
        level: ThresholdLevel::Fixed(target.level),
        ..config
    };
    fastest_of("find_target (Otsu)", 400, || {
        drop(black_box(find_target(&img, &config)))
    });
    fastest_of("find_target (fixed level)", 400, || {
        drop(black_box(find_target(&img, &fixed)))
    });
    fastest_of("boundary_image (target mask)", 400, || {
        drop(black_box(boundary_image(&mask, &params)))
    });
    fastest_of("label_blobs", 400, || drop(black_box(label_blobs(&binary))));
    fastest_of("imageproc connected_components", 400, || {
        drop(black_box(connected_components(
            &binary,
            Connectivity::Eight,
            Luma([0u8]),
        )))
    });

    let tray = tray_frame();
    let parts_config = PartsConfig {
        level: ThresholdLevel::Fixed(130),
        filter: BlobFilter {
            max_area: 200_000,
            ..BlobFilter::default()
        },
        ..PartsConfig::default()
    };
    let found = find_parts(&tray, &parts_config).expect("valid");
    eprintln!("tray frame: {} parts found", found.len());
    fastest_of("find_parts (tray: 3 touching parts)", 100, || {
        drop(black_box(find_parts(&tray, &parts_config)))
    });

    let mut g = c.benchmark_group("vision_frame_640x480");
    g.bench_function("find_target (Otsu)", |bench| {
        bench.iter(|| find_target(black_box(&img), &config))
    });
    let fixed = TargetConfig {
        level: ThresholdLevel::Fixed(target.level),
        ..config
    };
    g.bench_function("find_target (fixed level)", |bench| {
        bench.iter(|| find_target(black_box(&img), &fixed))
    });
    g.bench_function("boundary_image (target mask)", |bench| {
        bench.iter(|| boundary_image(black_box(&mask), &params))
    });
    g.bench_function("target.mask + boundary_image", |bench| {
        bench.iter(|| {
            let mask = target.mask(black_box(&img)).expect("mask");
            boundary_image(&mask, &params)
        })
    });
    g.bench_function("find_parts (tray: 3 touching parts)", |bench| {
        bench.iter(|| find_parts(black_box(&tray), &parts_config))
    });
    g.bench_function("fill_holes", |bench| {
        bench.iter(|| fill_holes(black_box(&mask)))
    });
    g.bench_function("threshold", |bench| {
        bench.iter(|| threshold(black_box(&img), target.level))
    });
    g.bench_function("label_blobs (brushfire + features)", |bench| {
        bench.iter(|| label_blobs(black_box(&binary)))
    });
    g.bench_function("imageproc connected_components (labels only)", |bench| {
        bench.iter(|| connected_components(black_box(&binary), Connectivity::Eight, Luma([0u8])))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
