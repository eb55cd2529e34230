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

/// One whole iteration on the simulated cell: render the eye-in-hand and
/// side frames, find the target and the gap, one PD step, one arm move (back
/// to the same start, so every iteration sees the same scene).
#[cfg(feature = "sim")]
fn simulated_iteration(c: &mut Criterion) {
    use vgr::cell::Devices;
    use vgr::cell::positioning::{Positioner, VisionEstimator};
    use vgr::hal::{Arm, WorldPose};
    use vgr::sim::{LibraryPart, PartPose, SimCell, SimConfig};

    let cell = SimCell::new(SimConfig::default(), 1).expect("valid cell");
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))
        .expect("on the table");
    let mut rig = Devices::new(cell.eye_camera(), cell.side_camera(), cell.arm(), ());
    let start = WorldPose::new(-25.0, 10.0, 230.0, 0.0);
    rig.move_to(start).expect("reachable");
    let geometry = ServoGeometry::default();
    let positioner = Positioner::new(Strategy::VisualServo, geometry, VisionEstimator::default());
    let desired = positioner.default_desired(155.0);
    let mut servo = PdServo::new(
        geometry,
        GainSchedule::for_strategy(Strategy::VisualServo),
        ServoConfig::default(),
    )
    .expect("valid servo");
    c.bench_function(
        "simulated iteration (render eye + side, vision, step, move)",
        |b| {
            b.iter(|| {
                let (_, _, state) = positioner.measure(&mut rig).expect("devices work");
                let state = state.expect("target in view");
                let command = servo.step(&state, &desired).expect("finite");
                rig.arm.move_to(start).expect("reachable");
                black_box(command)
            })
        },
    );
}

#[cfg(feature = "sim")]
criterion_group!(benches, pd_step, simulated_iteration);
#[cfg(not(feature = "sim"))]
criterion_group!(benches, pd_step);
criterion_main!(benches);
