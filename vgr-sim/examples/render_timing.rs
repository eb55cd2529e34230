//! Rough per-frame render timing without criterion (for quick checks):
//! `cargo run --release -p vgr-sim --example render_timing`.

use std::time::Instant;

use vgr_hal::{Arm, Camera, WorldPose};
use vgr_sim::{LibraryPart, PartPose, SimCell, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for (label, part) in [
        ("empty", None),
        ("good cup", Some(LibraryPart::GoodCup)),
        ("sleeve", Some(LibraryPart::Sleeve)),
    ] {
        let mut cfg = SimConfig::default();
        if std::env::var("NO_NOISE").is_ok() {
            cfg.eye.noise_sigma = 0.0;
            cfg.side.noise_sigma = 0.0;
        }
        if std::env::var("NO_LIGHT").is_ok() {
            cfg.table.gradient = [0.0, 0.0];
        }
        let cell = SimCell::new(cfg, 1)?;
        if let Some(p) = part {
            let p = p.part();
            let h = p.height();
            cell.place_part(p, PartPose::new(0.0, 0.0, 0.4))?;
            cell.arm()
                .move_to(WorldPose::new(-40.0, 0.0, h + 103.0, 0.0))?;
        }
        for (name, mut cam) in [("eye", cell.eye_camera()), ("side", cell.side_camera())] {
            let mut times = Vec::new();
            for _ in 0..60 {
                let t = Instant::now();
                std::hint::black_box(cam.capture()?);
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            println!(
                "{label:>10} {name:>4}: median {:.3} ms, min {:.3} ms",
                times[30], times[0]
            );
        }
    }
    Ok(())
}
