//! Renders eye-in-hand and side frames of every library part to PNG files.
//!
//! `cargo run -p vgr-sim --example sim_frames -- [OUT_DIR]` (default `out/sim`).

use vgr_hal::{Arm, Camera, WorldPose};
use vgr_sim::{LibraryPart, PartPose, SimCell, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "out/sim".into());
    std::fs::create_dir_all(&out)?;
    for (k, lp) in LibraryPart::ALL.iter().enumerate() {
        let cell = SimCell::new(SimConfig::default(), k as u64)?;
        let part = lp.part();
        let h = part.height();
        cell.place_part(part, PartPose::new(0.0, 0.0, 0.4))?;
        let mut arm = cell.arm();
        // Camera roughly above the part: the camera sits 40 mm along tool x.
        arm.move_to(WorldPose::new(-40.0, 0.0, h + 103.0, 0.0))?;
        let eye = cell.eye_camera().capture()?;
        let side = cell.side_camera().capture()?;
        let name = lp.name().replace(' ', "_");
        eye.image.save(format!("{out}/{name}_eye.png"))?;
        side.image.save(format!("{out}/{name}_side.png"))?;
        println!("{}: {}", lp.name(), cell.time().as_secs_f64());
    }
    Ok(())
}
