//! Table 6 of the thesis, reproduced: the quadtree planner forced to each
//! expansion level (early stop off) on 640×480 boundary images of the four
//! object classes of §8.2.2, with the points sampled at that level and the
//! median planning time; then the early-stopped plan and the exhaustive
//! reference, with the cost ratio quadtree / exhaustive.
//!
//! `cargo run --release --example planner_levels`

use vgr_grasp::{Gripper, PlannerConfig, plan_exhaustive, plan_grasp};
use vgr_vision::{ShellParams, boundary_image};

#[path = "../benches/support/median.rs"]
mod median;
#[path = "../vgr-grasp/tests/common/shapes.rs"]
mod shapes;

use median::median_us;

/// The thesis' Table 6: level, points, average time (s).
const THESIS: [(u8, u32, f64); 5] = [
    (1, 32, 0.093233),
    (2, 128, 0.453123),
    (3, 512, 1.20644),
    (4, 2048, 2.4762),
    (5, 8192, 7.79045),
];

/// Table 6 of the thesis: the quadtree planner at each expansion level on
/// the four object classes, against the exhaustive reference.
#[derive(clap::Parser)]
#[command(version, about)]
struct Args {}

fn main() {
    let Args {} = <Args as clap::Parser>::parse();
    let cases: Vec<_> = shapes::classes()
        .into_iter()
        .map(|(name, mask, opening)| {
            let image = boundary_image(&mask, &ShellParams::default()).expect("valid mask");
            (
                name,
                image,
                shapes::centroid(&mask),
                Gripper::new(5.0, opening, 16.0, 12.0),
            )
        })
        .collect();
    println!(
        "Table 6 reproduction: 640×480, early stop off, median of 201 runs, mean over {} classes",
        cases.len()
    );
    println!(
        "{:>5} {:>12} {:>14} {:>14} {:>12} {:>14}",
        "level", "max points", "points (mean)", "median µs", "thesis pts", "thesis time s"
    );
    for &(level, thesis_points, thesis_s) in &THESIS {
        let config = PlannerConfig {
            max_level: level,
            early_stop: false,
            ..PlannerConfig::default()
        };
        let (mut points, mut time) = (0.0, 0.0);
        for (_, image, c, gripper) in &cases {
            let report = plan_grasp(image, *c, gripper, &config).expect("valid input");
            points += report.levels.last().map_or(0, |l| l.candidates) as f64;
            time += median_us(201, || {
                std::hint::black_box(plan_grasp(image, *c, gripper, &config).ok());
            });
        }
        let n = cases.len() as f64;
        println!(
            "{level:>5} {:>12} {:>14.1} {:>14.1} {thesis_points:>12} {thesis_s:>14.3}",
            2 * 4u32.pow(u32::from(level) + 1),
            points / n,
            time / n
        );
    }
    println!("\nEarly stop (defaults) against the exhaustive reference");
    println!(
        "{:>16} {:>6} {:>10} {:>10} {:>12} {:>12} {:>8}",
        "class", "level", "cost", "exh. cost", "median µs", "exh. µs", "ratio"
    );
    for (name, image, c, gripper) in &cases {
        let config = PlannerConfig::default();
        let quick = plan_grasp(image, *c, gripper, &config).expect("valid input");
        let full = plan_exhaustive(image, *c, gripper, &config).expect("valid input");
        let t_quick = median_us(201, || {
            std::hint::black_box(plan_grasp(image, *c, gripper, &config).ok());
        });
        let t_full = median_us(21, || {
            std::hint::black_box(plan_exhaustive(image, *c, gripper, &config).ok());
        });
        let cost = |r: &vgr_grasp::PlanReport| r.grasp.map_or(f64::NAN, |g| g.cost);
        println!(
            "{name:>16} {:>6} {:>10.3} {:>10.3} {t_quick:>12.1} {t_full:>12.1} {:>8.2}",
            quick.final_level(),
            cost(&quick),
            cost(&full),
            cost(&quick) / cost(&full).max(0.01)
        );
    }
}
