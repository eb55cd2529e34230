//! Records the calibration sets on the simulated cell by moving the arm
//! (the linear grid of §4.1 and the 3000-point two-box set of §6.2, Fig. 18),
//! fits the linear calibration, trains the 3-25-3 network, prints the epochs
//! and final error, writes the convergence plot (Fig. 19) and saves both models.
//!
//! ```text
//! cargo run --release --example train_calibration -- --seed 1 --out out/calibration
//! ```

#[path = "support/plot.rs"]
mod plot;

use std::path::PathBuf;

use clap::Parser;
use vgr::cell::positioning::{Positioner, VisionEstimator};
use vgr::cell::{CalibrationPlan, Devices, record_and_fit};
use vgr::hal::WorldPose;
use vgr::kinematics::{ComputedKinematics, ServoGeometry};
use vgr::servo::Strategy;
use vgr::sim::{LibraryPart, PartPose, SimCell, SimConfig};

type AnyError = Box<dyn std::error::Error>;

/// Records the calibration sets on the simulated cell, fits both models,
/// plots the training and saves the models.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Seed of the simulator, the two-box sampler and the network.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where the plot and the models go.
    #[arg(long, default_value = "out/calibration")]
    out: PathBuf,
}

fn main() -> Result<(), AnyError> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    let Args { seed, out } = Args::parse();
    std::fs::create_dir_all(&out)?;

    let cell = SimCell::new(SimConfig::default(), seed)?;
    let cup = LibraryPart::GoodCup.part();
    let height = cup.height();
    cell.place_part(cup, PartPose::new(0.0, 0.0, 0.0))?;
    let mut rig = Devices::new(cell.eye_camera(), cell.side_camera(), cell.arm(), ());
    let geometry = ServoGeometry::default();
    // Start roughly above the cup, well above the grasping height.
    rig.move_to(WorldPose::new(
        -geometry.mount_offset[0] + 10.0,
        -8.0,
        height + 130.0,
        0.0,
    ))?;
    let base = Positioner::new(Strategy::VisualServo, geometry, VisionEstimator::default());
    let desired = base.default_desired(155.0);
    let mut plan = CalibrationPlan::default();
    plan.two_box.seed = seed;
    plan.neural.seed = seed;

    let started = std::time::Instant::now();
    let calibration = record_and_fit(&base, &mut rig, &desired, &plan)?;
    let elapsed = started.elapsed().as_secs_f64();
    let report = calibration.neural.report();
    println!(
        "reference pose ({:.2}, {:.2}, {:.2}) mm, state ({:.2}, {:.2}, {:.2}) px",
        calibration.reference_pose.x,
        calibration.reference_pose.y,
        calibration.reference_pose.z,
        calibration.reference_state.u,
        calibration.reference_state.v,
        calibration.reference_state.w,
    );
    println!(
        "recorded {} grid samples and {} two-box samples ({} of {} planned poses skipped: out of the envelope or the gripper out of the side view)",
        calibration.linear_samples.len(),
        calibration.network_samples.len(),
        calibration.skipped,
        plan.grid.points.iter().product::<usize>() + plan.two_box.len(),
    );
    let linear = &calibration.linear;
    println!(
        "linear: slopes {:.4} / {:.4} px/mm, misalignment {:.3}°, depth polynomial {:?}",
        linear.slope_x(),
        linear.slope_y(),
        linear.angle().to_degrees(),
        linear.depth_polynomial(),
    );
    println!(
        "network 3-{}-3: {} epochs, final error {:.4} (normalised RMS; target {}), converged {}",
        plan.neural.hidden,
        report.epochs,
        report.final_error,
        plan.neural.train.target_error,
        report.converged,
    );
    println!("recording and training took {elapsed:.1} s wall-clock");

    // Fit quality on the recorded samples, in mm of the move to the reference.
    for (name, model) in [
        ("linear", &*calibration.linear as &dyn ComputedKinematics),
        ("neural", &*calibration.neural as &dyn ComputedKinematics),
    ] {
        let mut sum = 0.0;
        let mut n = 0usize;
        for s in &calibration.network_samples {
            if let Ok(o) = model.target_offset(&s.state) {
                let truth = s.pose.offset_to(&calibration.reference_pose);
                sum += (o.dx - truth.dx).powi(2)
                    + (o.dy - truth.dy).powi(2)
                    + (o.dz - truth.dz).powi(2);
                n += 1;
            }
        }
        println!(
            "{name}: RMS move error over the two-box samples {:.2} mm ({n} samples)",
            (sum / n.max(1) as f64).sqrt()
        );
    }

    let history: Vec<(f64, f64)> = report
        .history
        .iter()
        .enumerate()
        .map(|(i, &e)| (i as f64, e))
        .collect();
    plot::line_chart(
        &out.join("fig19_network_convergence.png"),
        "Network convergence (Fig. 19)",
        "epoch",
        "RMS error (normalised)",
        &[plot::Series {
            name: "training error".into(),
            points: history,
        }],
        true,
    )?;
    let models = serde_json::json!({
        "desired": calibration.desired,
        "reference_pose": calibration.reference_pose,
        "linear": &*calibration.linear,
        "neural": &*calibration.neural,
    });
    std::fs::write(
        out.join("calibration.json"),
        serde_json::to_string_pretty(&models)?,
    )?;
    println!(
        "wrote {} and {}",
        out.join("fig19_network_convergence.png").display(),
        out.join("calibration.json").display()
    );
    Ok(())
}
