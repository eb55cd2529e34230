//! The cost of recording a cell cycle to MCAP: one sorting cycle (the
//! thesis' good cup, the look-and-move hybrid) on the simulated cell, with
//! and without every device call, frame, plan and record written to an
//! in-memory MCAP file.
//!
//! `cargo bench --bench recording -- --warm-up-time 2 --measurement-time 10`

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use vgr::cell::recording::CellRecorder;
use vgr::cell::{Calibration, CellConfig, Devices, SortingCell};
use vgr::drivers::record::{CameraRole, Recorded, Recorder};
use vgr::scenarios::{
    calibrate_on_fresh_sim, sim_devices, small_calibration_plan, thesis_scenarios,
};
use vgr::servo::Strategy;
use vgr::sim::{SimCell, SimConfig};

fn config() -> CellConfig {
    let mut config = CellConfig::default();
    config.positioning.strategy = Strategy::LookAndMoveHybrid;
    config
}

fn bench(c: &mut Criterion) {
    let calibration: Calibration =
        calibrate_on_fresh_sim(11, &config(), &small_calibration_plan()).expect("calibrates");
    let scenario = thesis_scenarios().remove(0);
    let sim = SimCell::new(SimConfig::default(), 11).expect("default sim");
    let mut group = c.benchmark_group("cycle");
    group.sample_size(20);

    let mut plain =
        SortingCell::new(config(), sim_devices(&sim), calibration.clone()).expect("valid");
    group.bench_function("plain", |b| {
        b.iter(|| {
            scenario.present(&sim).expect("fits");
            black_box(plain.sort_one())
        })
    });

    group.bench_function("recorded", |b| {
        b.iter_batched(
            || {
                // A fresh in-memory file per cycle, so memory stays flat.
                scenario.present(&sim).expect("fits");
                let recorder = Recorder::in_memory().expect("in memory");
                let devices = Devices::new(
                    Recorded::camera(sim.eye_camera(), &recorder, CameraRole::Eye),
                    Recorded::camera(sim.side_camera(), &recorder, CameraRole::Side),
                    Recorded::device(sim.arm(), &recorder),
                    Recorded::device(sim.gripper(), &recorder),
                );
                let cell = SortingCell::new(config(), devices, calibration.clone()).expect("valid");
                (cell, CellRecorder::new(&recorder), recorder)
            },
            |(mut cell, mut cell_recorder, recorder)| {
                let record = cell.sort_one_observed(&mut cell_recorder);
                cell_recorder.finish_cycle(&record).expect("written");
                black_box(recorder.finish().expect("finished").bytes.map(|b| b.len()))
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
