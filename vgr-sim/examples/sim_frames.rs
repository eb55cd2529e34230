//! Renders eye-in-hand and side frames of every library part to PNG files,
//! plus a held part: `cargo run -p vgr-sim --example sim_frames -- [OUT_DIR]`
//! (default `out/sim`).

use vgr_hal::{Arm, Camera, Gripper, WorldPose};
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
        // The camera sits about 40 mm along the tool's x axis: put it a
        // little beside the part so the near walls show, at the thesis'
        // working height (w ≈ 155 px, about 103 mm above the part).
        arm.move_to(WorldPose::new(-65.0, -20.0, h + 103.0, 0.0))?;
        let eye = cell.eye_camera().capture()?;
        let side = cell.side_camera().capture()?;
        let name = lp.name().replace(' ', "_");
        eye.image.save(format!("{out}/{name}_eye.png"))?;
        side.image.save(format!("{out}/{name}_side.png"))?;
    }
    // A cup grasped across the y axis and lifted.
    let cell = SimCell::new(SimConfig::default(), 99)?;
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))?;
    let (mut arm, mut gripper) = (cell.arm(), cell.gripper());
    arm.move_to(WorldPose::new(0.0, 0.0, 25.0, std::f64::consts::FRAC_PI_2))?;
    println!("grasp: {:?}", gripper.close()?);
    arm.move_to(WorldPose::new(0.0, 0.0, 120.0, std::f64::consts::FRAC_PI_2))?;
    cell.eye_camera()
        .capture()?
        .image
        .save(format!("{out}/held_eye.png"))?;
    cell.side_camera()
        .capture()?
        .image
        .save(format!("{out}/held_side.png"))?;
    println!("simulated time {:.2} s", cell.time().as_secs_f64());
    Ok(())
}
