//! Extreme but finite inputs (huge times, huge coordinates, huge images):
//! typed errors or sane results, never a panic.

#![allow(clippy::unwrap_used)]

use std::time::Duration;

use vgr_hal::{Arm, Camera, Gripper, WorldPose};
use vgr_sim::{
    ArmWorkspace, LibraryPart, MAX_IMAGE_SIDE, Outline, PartPose, SimCell, SimConfig, SimError,
};

#[test]
fn a_huge_frame_time_does_not_panic_the_clock() {
    let mut cfg = SimConfig::default();
    cfg.eye.frame_time_s = 1e300;
    let cell = SimCell::new(cfg, 1).unwrap();
    let mut eye = cell.eye_camera();
    let a = eye.capture().unwrap();
    let b = eye.capture().unwrap();
    // 1e300 s does not fit a Duration: the clock saturates.
    assert_eq!(a.timestamp, Some(Duration::MAX));
    assert!(b.timestamp >= a.timestamp);
    assert_eq!(cell.time(), Duration::MAX);
}

#[test]
fn a_huge_move_time_does_not_panic_the_clock() {
    let mut cfg = SimConfig::default();
    cfg.arm.move_time_s = f64::MAX;
    let cell = SimCell::new(cfg, 1).unwrap();
    let mut arm = cell.arm();
    // Three moves of f64::MAX seconds sum to infinity.
    for _ in 0..3 {
        arm.move_to(WorldPose::new(0.0, 0.0, 150.0, 0.0)).unwrap();
    }
    assert_eq!(cell.time(), Duration::MAX);
    let frame = cell.eye_camera().capture().unwrap();
    assert_eq!(frame.timestamp, Some(Duration::MAX));
}

#[test]
fn huge_workspace_and_poses_render_and_grasp_without_panic() {
    let mut cfg = SimConfig::default();
    cfg.table.half_x = 1e300;
    cfg.table.half_y = 1e300;
    cfg.side.camera.position[0] = -1e301;
    cfg.arm.workspace = ArmWorkspace {
        min: WorldPose::new(-1e305, -1e305, 0.0, -1e300),
        max: WorldPose::new(1e305, 1e305, 1e305, 1e300),
    };
    cfg.bins.clear();
    let cell = SimCell::new(cfg, 2).unwrap();
    cell.place_part(
        LibraryPart::Sleeve.part(),
        PartPose::new(1e299, -1e299, 1e299),
    )
    .unwrap();
    cell.place_part(LibraryPart::Brace.part(), PartPose::new(0.0, 0.0, 0.3))
        .unwrap();
    let (mut eye, mut side, mut arm, mut gripper) = (
        cell.eye_camera(),
        cell.side_camera(),
        cell.arm(),
        cell.gripper(),
    );
    for p in [
        WorldPose::new(1e299, -1e299, 10.0, 1e299),
        WorldPose::new(1e305, 1e305, 1e305, 1e300),
        WorldPose::new(0.0, 0.0, 1e-300, 0.0),
        WorldPose::new(0.0, 0.0, 3.0, 0.0),
    ] {
        arm.move_to(p).unwrap();
        let _ = eye.capture().unwrap();
        let _ = side.capture().unwrap();
        let _ = gripper.close().unwrap();
        gripper.open().unwrap();
    }
}

#[test]
fn huge_gripper_and_camera_numbers_do_not_panic() {
    let mut cfg = SimConfig::default();
    cfg.gripper.max_opening = 1e308;
    cfg.gripper.finger_depth = 1e308;
    cfg.gripper.finger_width = 1e308;
    cfg.gripper.finger_length = 1e308;
    cfg.gripper.body_height = 1e308;
    cfg.gripper.body_width = 1e308;
    cfg.gripper.friction = 1e308;
    cfg.eye.noise_sigma = 1e308;
    cfg.side.noise_sigma = 1e308;
    cfg.eye.wall_shade = 1e308;
    cfg.eye.camera.focal_px = 1e308;
    cfg.side.camera.focal_px = 1e308;
    cfg.table.gradient = [1e300, -1e300];
    cfg.faults.eye.burst_sigma = 1e308;
    cfg.faults.eye.burst_probability = 1.0;
    let cell = SimCell::new(cfg, 3).unwrap();
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    let _ = cell.eye_camera().capture().unwrap();
    let _ = cell.side_camera().capture().unwrap();
    cell.arm()
        .move_to(WorldPose::new(0.0, 0.0, 20.0, 0.0))
        .unwrap();
    let _ = cell.gripper().close().unwrap();
    let _ = cell.eye_camera().capture().unwrap();
    let _ = cell.side_camera().capture().unwrap();
}

#[test]
fn tiny_images_render() {
    let mut cfg = SimConfig::default();
    cfg.eye.camera.width = 1;
    cfg.eye.camera.height = 1;
    cfg.side.camera.width = 1;
    cfg.side.camera.height = 1;
    let cell = SimCell::new(cfg, 4).unwrap();
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    assert_eq!(
        cell.eye_camera().capture().unwrap().image.dimensions(),
        (1, 1)
    );
    assert_eq!(
        cell.side_camera().capture().unwrap().image.dimensions(),
        (1, 1)
    );
}

#[test]
fn an_outline_whose_area_overflows_is_refused() {
    // Each cross product is 1e308 (finite), their sum overflows to ∞.
    let s = 1e154;
    let r = Outline::polygon(vec![[-s, -s], [s, -s], [s, s], [-s, s]]);
    assert!(matches!(r, Err(SimError::InvalidOutline(_))), "{r:?}");
    // Large but representable outlines still work, with a finite centroid.
    let s = 1e100;
    let o = Outline::polygon(vec![[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]]).unwrap();
    assert!((o.area() / (s * s) - 1.0).abs() < 1e-12);
    let c = o.centroid();
    assert!((c[0] / s - 0.5).abs() < 1e-12 && (c[1] / s - 0.5).abs() < 1e-12);
}

#[test]
fn an_absurd_image_size_is_refused_not_allocated() {
    let refused =
        |cfg: SimConfig| matches!(SimCell::new(cfg, 1), Err(SimError::InvalidConfig { .. }));
    let mut cfg = SimConfig::default();
    cfg.eye.camera.width = u32::MAX;
    cfg.eye.camera.height = u32::MAX;
    assert!(refused(cfg));
    let mut cfg = SimConfig::default();
    cfg.side.camera.width = u32::MAX;
    cfg.side.camera.height = u32::MAX;
    assert!(refused(cfg));
    let mut cfg = SimConfig::default();
    cfg.side.camera.height = MAX_IMAGE_SIDE + 1;
    assert!(refused(cfg));
    // The limit itself is accepted and renders at that size.
    let mut cfg = SimConfig::default();
    cfg.eye.camera.width = MAX_IMAGE_SIDE;
    cfg.eye.camera.height = 2;
    let cell = SimCell::new(cfg, 1).unwrap();
    let frame = cell.eye_camera().capture().unwrap();
    assert_eq!(frame.image.dimensions(), (MAX_IMAGE_SIDE, 2));
}

#[test]
fn an_arm_error_that_sends_the_tool_to_infinity_does_not_panic() {
    let mut cfg = SimConfig::default();
    cfg.arm.scale = [f64::MAX, f64::MAX, f64::MAX];
    cfg.arm.offset.dtheta = f64::MAX;
    cfg.arm.noise_mm = f64::MAX;
    cfg.arm.noise_rad = f64::MAX;
    let cell = SimCell::new(cfg, 6).unwrap();
    cell.place_part(
        LibraryPart::BackingPlate.part(),
        PartPose::new(0.0, 0.0, 0.0),
    )
    .unwrap();
    let (mut arm, mut gripper) = (cell.arm(), cell.gripper());
    for z in [150.0, 2.0] {
        arm.move_to(WorldPose::new(10.0, -10.0, z, 0.1)).unwrap();
        let _ = cell.eye_camera().capture().unwrap();
        let _ = cell.side_camera().capture().unwrap();
        let _ = gripper.close().unwrap();
        let _ = cell.true_eye_camera_pose();
        gripper.open().unwrap();
    }
}
