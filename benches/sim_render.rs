//! Simulator frame rendering: one 640×480 eye-in-hand frame and one side
//! frame, each a full `capture()` (render, lighting, noise), per library part.
//!
//! `cargo bench --bench sim_render -- --warm-up-time 1 --measurement-time 2`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vgr::hal::{Arm, Camera, WorldPose};
use vgr::sim::{LibraryPart, PartPose, SimCell, SimConfig};

fn cell_with(part: LibraryPart) -> SimCell {
    let cell = SimCell::new(SimConfig::default(), 1).expect("default config is valid");
    let p = part.part();
    let h = p.height();
    cell.place_part(p, PartPose::new(0.0, 0.0, 0.4))
        .expect("origin is on the table");
    // The thesis' working height: about 155 px (≈ 103 mm) above the part.
    cell.arm()
        .move_to(WorldPose::new(-40.0, 0.0, h + 103.0, 0.0))
        .expect("inside the workspace");
    cell
}

fn bench(c: &mut Criterion) {
    for part in [
        LibraryPart::GoodCup,
        LibraryPart::MergedEllipses,
        LibraryPart::Sleeve,
    ] {
        let cell = cell_with(part);
        let mut eye = cell.eye_camera();
        c.bench_function(&format!("sim eye frame 640x480 ({})", part.name()), |b| {
            b.iter(|| black_box(eye.capture().expect("no faults configured")))
        });
    }
    let cell = cell_with(LibraryPart::GoodCup);
    let mut side = cell.side_camera();
    c.bench_function("sim side frame 640x480 (good cup)", |b| {
        b.iter(|| black_box(side.capture().expect("no faults configured")))
    });
    let empty = SimCell::new(SimConfig::default(), 1).expect("default config is valid");
    let mut eye = empty.eye_camera();
    c.bench_function("sim eye frame 640x480 (empty table)", |b| {
        b.iter(|| black_box(eye.capture().expect("no faults configured")))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
