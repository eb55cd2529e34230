//! `PdServo::step` (target: under 5 µs) and one whole simulated iteration:
//! render both cameras, find the target and the side gap, step, move.
//!
//! `cargo bench --bench servo_step -- --warm-up-time 1 --measurement-time 2`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vgr_kinematics::{ImageState, ServoGeometry};
use vgr_servo::{GainSchedule, PdServo, ServoConfig, Strategy};

fn pd_step(c: &mut Criterion) {
    let geometry = ServoGeometry::default();
    let desired = ImageState::new(geometry.cx, geometry.cy, 155.0, 0.0);
    let mut servo = PdServo::new(
        geometry,
        GainSchedule::for_strategy(Strategy::VisualServo),
        ServoConfig::default(),
    )
    .expect("valid servo");
    let measured = [
        ImageState::new(410.0, 180.0, 230.0, 0.1),
        ImageState::new(330.0, 250.0, 160.0, 0.0),
    ];
    let mut i = 0;
    c.bench_function(
        "PdServo::step (derived J⁻¹, coarse/fine alternating)",
        |b| {
            b.iter(|| {
                i ^= 1;
                black_box(servo.step(black_box(&measured[i]), black_box(&desired)))
            })
        },
    );
}

criterion_group!(benches, pd_step);
criterion_main!(benches);
