//! Speed of the computed-kinematics pieces: `Mlp::forward` (3-25-3, target
//! < 1 µs), training on the thesis' 3000-point two-box plan to the 0.02
//! error (target < 5 s), and `inverse_jacobian` (target < 1 µs).
//!
//! `cargo bench --bench mlp -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Point3;
use vgr::kinematics::{
    ImageState, PinholeCamera, ServoGeometry, SideCamera, TwoBoxWorkspace, WorldPose,
    inverse_jacobian, point_image_state,
};
use vgr::nn::{Dataset, Mlp, TrainConfig};

/// The calibration data set of §6.2: the two-box plan over a target seen by
/// a misaligned perspective camera, `(u, v, w)` → tool `(x, y, z)`.
fn calibration_data() -> Dataset {
    let mut camera = PinholeCamera::default();
    camera.mount.yaw = 2f64.to_radians();
    camera.mount.pitch = 0.03;
    camera.mount.offset[2] = 60.0;
    let side = SideCamera::default();
    let target = Point3::new(0.0, 0.0, 20.0);
    let base = WorldPose::new(-camera.mount.offset[0], 0.0, 50.0, 0.0);
    let mut data = Dataset::new(3, 3).expect("widths");
    for pose in TwoBoxWorkspace::default().sample(&base).expect("plan") {
        let s = point_image_state(&camera, &side, &target, 0.0, &pose).expect("visible");
        data.push(&[s.u, s.v, s.w], &[pose.x, pose.y, pose.z])
            .expect("finite");
    }
    data
}

fn forward(c: &mut Criterion) {
    let net = Mlp::new(&[3, 25, 3], 1).expect("sizes");
    let mut ws = net.workspace();
    let mut out = [0.0; 3];
    let mut group = c.benchmark_group("mlp_forward");
    group.bench_function("forward_into 3-25-3", |b| {
        b.iter(|| {
            net.forward_into(black_box(&[310.0, 250.0, 60.0]), &mut ws, &mut out)
                .expect("input");
            black_box(out)
        })
    });
    group.bench_function("forward 3-25-3 (allocating)", |b| {
        b.iter(|| {
            net.forward(black_box(&[310.0, 250.0, 60.0]))
                .expect("input")
        })
    });
    group.finish();
}

fn train(c: &mut Criterion) {
    let data = calibration_data();
    let config = TrainConfig::default();
    let momentum_only = TrainConfig {
        delta_bar_delta: None,
        ..config
    };
    for (name, cfg) in [
        ("delta-bar-delta", &config),
        ("momentum alone", &momentum_only),
    ] {
        let mut net = Mlp::new(&[3, 25, 3], 1).expect("sizes");
        let report = net.train(&data, cfg).expect("trains");
        println!(
            "two-box plan, 3000 points, {name}: {} epochs to {:.4} (converged: {})",
            report.epochs, report.final_error, report.converged
        );
    }
    let mut group = c.benchmark_group("mlp_train");
    group.sample_size(10);
    group.bench_function("two-box 3000 points to 0.02 (delta-bar-delta)", |b| {
        b.iter(|| {
            let mut net = Mlp::new(&[3, 25, 3], 1).expect("sizes");
            net.train(black_box(&data), &config).expect("trains")
        })
    });
    group.finish();
}

fn jacobian(c: &mut Criterion) {
    let geometry = ServoGeometry::default().at_heading(0.3);
    let state = ImageState::new(350.0, 200.0, 80.0, 0.1);
    let mut group = c.benchmark_group("inverse_jacobian");
    group.bench_function("inverse_jacobian", |b| {
        b.iter(|| inverse_jacobian(black_box(&state), black_box(&geometry)).expect("regular"))
    });
    group.finish();
}

criterion_group!(benches, forward, train, jacobian);
criterion_main!(benches);
