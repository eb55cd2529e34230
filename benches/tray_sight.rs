//! The cost of telling a tray part from the neighbour it touches
//! (`TrackingEstimator::sight`) on a 640×480 frame: a 60 px disc (the part,
//! seen alone before) with a 130 × 140 px block pressed along its side, one
//! blob at the default core level that splits off at a higher one. Beside
//! it, the `find_parts` call every frame makes anyway.
//!
//! `cargo bench --bench tray_sight -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use image::{GrayImage, Luma};
#[path = "support/fastest.rs"]
mod fastest;
use fastest::fastest_of;

use vgr::cell::positioning::{Sighting, StateEstimator, TrackingEstimator};
use vgr::hal::{Arm, Camera, WorldPose};
use vgr::kinematics::PinholeCamera;
use vgr::sim::{LibraryPart, PartPose, SimCell, SimConfig};
use vgr::vision::find_parts;

/// The disc at (300, 240), alone or with the block against it.
fn frame(block: bool) -> GrayImage {
    GrayImage::from_fn(640, 480, |x, y| {
        let (x, y) = (f64::from(x), f64::from(y));
        let disc = (x - 300.0).hypot(y - 240.0) <= 60.0;
        let slab = block && (330.0..460.0).contains(&x) && (170.0..310.0).contains(&y);
        Luma([if disc || slab { 210 } else { 60 }])
    })
}

fn bench(c: &mut Criterion) {
    // A real side-camera frame (a cup under the tool) for the gap.
    let sim = SimCell::new(SimConfig::default(), 6).expect("default sim");
    sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(40.0, 0.0, 0.0))
        .expect("on the table");
    let pose = WorldPose::new(0.0, 0.0, 228.0, 0.0);
    sim.arm().move_to(pose).expect("reachable");
    let side = sim.side_camera().capture().expect("a frame").image;
    let camera = PinholeCamera::default();
    let at = TrackingEstimator::new([0.0, 0.0], camera)
        .locate(&pose, (300.0, 240.0))
        .expect("in front");
    let tracker = TrackingEstimator::new(at, camera);
    tracker
        .estimate_at(&frame(false), &side, &pose)
        .expect("the part, alone");
    let merged = frame(true);
    let parts = find_parts(&merged, &tracker.parts).expect("valid");
    let sighting = tracker.sight(&parts, &pose).expect("valid");
    eprintln!(
        "merged frame: {} piece(s); the part {}",
        parts.len(),
        match sighting {
            Sighting::SplitOff { .. } => "split off",
            Sighting::Alone(_) => "alone",
            Sighting::NotAlone(_) => "not alone",
            Sighting::NotSeen => "not seen",
        }
    );
    fastest_of("find_parts (disc and block, one blob)", 100, || {
        drop(black_box(find_parts(&merged, &tracker.parts)))
    });
    fastest_of("sight (split off at a higher core level)", 100, || {
        drop(black_box(tracker.sight(&parts, &pose)))
    });
    let mut g = c.benchmark_group("tray_sight_640x480");
    g.bench_function("find_parts (disc and block, one blob)", |b| {
        b.iter(|| find_parts(black_box(&merged), &tracker.parts))
    });
    g.bench_function("sight (split off at a higher core level)", |b| {
        b.iter(|| tracker.sight(black_box(&parts), &pose))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
