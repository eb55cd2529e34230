//! The quadtree planner per expansion level (Table 6) and the exhaustive
//! reference, on 640×480 boundary images of the four object classes.
//!
//! `cargo bench --bench grasp_levels -- --warm-up-time 1 --measurement-time 2`
//!
//! Before criterion runs, a Table-6 style table (level, points sampled at
//! that level, median time of a plan forced to that level with early stop
//! off, over all classes) is printed from a plain timing loop.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use vgr_grasp::{Gripper, PlannerConfig, plan_exhaustive, plan_grasp};
use vgr_vision::{BoundaryImage, ShellParams, boundary_image};

#[path = "support/median.rs"]
mod median;
#[path = "../vgr-grasp/tests/common/shapes.rs"]
mod shapes;

use median::median_us;

struct Case {
    name: &'static str,
    image: BoundaryImage,
    centroid: (f64, f64),
    gripper: Gripper,
}

fn cases() -> Vec<Case> {
    shapes::classes()
        .into_iter()
        .map(|(name, mask, opening)| Case {
            name,
            centroid: shapes::centroid(&mask),
            image: boundary_image(&mask, &ShellParams::default()).expect("valid mask"),
            gripper: Gripper::new(5.0, opening, 16.0, 12.0),
        })
        .collect()
}

fn forced(level: u8) -> PlannerConfig {
    PlannerConfig {
        max_level: level,
        early_stop: false,
        ..PlannerConfig::default()
    }
}

fn print_table(cases: &[Case]) {
    println!("\nTable 6 reproduction (640×480, early stop off, median of 101 runs per class)");
    println!("level | points at level (max) | median time per class, µs");
    println!(
        "      |                       | {}",
        cases
            .iter()
            .map(|c| format!("{:>16}", c.name))
            .collect::<String>()
    );
    for level in 1..=5u8 {
        let config = forced(level);
        let mut points = Vec::new();
        let mut times = String::new();
        for c in cases {
            let report = plan_grasp(&c.image, c.centroid, &c.gripper, &config).expect("valid");
            points.push(report.levels.last().map_or(0, |l| l.candidates));
            let us = median_us(101, || {
                black_box(plan_grasp(&c.image, c.centroid, &c.gripper, &config).ok());
            });
            times += &format!("{us:>16.1}");
        }
        let max_points = 2 * 4usize.pow(u32::from(level) + 1);
        println!(
            "{level:>5} | {:>10} ({max_points:>5})  | {times}",
            format!("{points:?}")
        );
    }
    let mut early = String::new();
    let mut exhaustive = String::new();
    for c in cases {
        let config = PlannerConfig::default();
        let report = plan_grasp(&c.image, c.centroid, &c.gripper, &config).expect("valid");
        let us = median_us(101, || {
            black_box(plan_grasp(&c.image, c.centroid, &c.gripper, &config).ok());
        });
        early += &format!("{:>11.1} (L{})", us, report.final_level());
        let us = median_us(21, || {
            black_box(plan_exhaustive(&c.image, c.centroid, &c.gripper, &config).ok());
        });
        exhaustive += &format!("{us:>16.1}");
    }
    println!("early stop (default)          | {early}");
    println!("plan_exhaustive               | {exhaustive}\n");
}

fn bench(c: &mut Criterion) {
    let cases = cases();
    print_table(&cases);
    for case in &cases {
        let mut group = c.benchmark_group(format!("grasp_levels/{}", case.name));
        for level in 1..=5u8 {
            let config = forced(level);
            group.bench_with_input(BenchmarkId::new("level", level), &config, |b, config| {
                b.iter(|| plan_grasp(&case.image, case.centroid, &case.gripper, config))
            });
        }
        let config = PlannerConfig::default();
        group.bench_function("early_stop", |b| {
            b.iter(|| plan_grasp(&case.image, case.centroid, &case.gripper, &config))
        });
        let refine = PlannerConfig {
            refine: true,
            ..config
        };
        group.bench_function("early_stop_refine", |b| {
            b.iter(|| plan_grasp(&case.image, case.centroid, &case.gripper, &refine))
        });
        group.bench_function("exhaustive", |b| {
            b.iter(|| plan_exhaustive(&case.image, case.centroid, &case.gripper, &config))
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
