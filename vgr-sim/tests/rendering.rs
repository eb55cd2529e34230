//! Rendering checked against geometry the test computes itself.

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

mod common;

use common::{blobs, side_gap};
use nalgebra::Point3;
use proptest::prelude::*;
use vgr_hal::{Arm, Camera, WorldPose};
use vgr_sim::{LibraryPart, Part, PartPose, SimCell, SimConfig};

/// An ideal cell (zero mount rotation, no noise) whose part walls render in
/// the table's gray, so the bright blob is exactly the top face.
fn top_face_cell(part: &Part) -> SimCell {
    let mut cfg = SimConfig::ideal();
    cfg.eye.wall_shade = f64::from(cfg.table.gray) / f64::from(part.gray());
    SimCell::new(cfg, 1).unwrap()
}

/// Blob centroid of the top face vs. the analytic projection of the part's
/// centroid at its top height.
fn centroid_error(lp: LibraryPart, part_pose: PartPose, tool: WorldPose) -> (f64, f64) {
    let part = lp.part();
    let cell = top_face_cell(&part);
    let (gray, h) = (part.gray(), part.height());
    cell.place_part(part, part_pose).unwrap();
    cell.arm().move_to(tool).unwrap();
    let frame = cell.eye_camera().capture().unwrap();
    let threshold = ((u16::from(gray) + u16::from(cell.config().table.gray)) / 2) as u8;
    let found = blobs(&frame.image, threshold);
    let blob = &found[0];
    let cam = cell.true_eye_camera();
    let (u, v) = cam
        .project(
            &cell.true_arm_pose(),
            &Point3::new(part_pose.x, part_pose.y, h),
        )
        .unwrap();
    (blob.cx - u, blob.cy - v)
}

#[test]
fn blob_centroid_lands_on_the_analytic_projection() {
    let cases = [
        (
            LibraryPart::GoodCup,
            PartPose::new(0.0, 0.0, 0.0),
            WorldPose::new(-40.0, 0.0, 160.0, 0.0),
        ),
        (
            LibraryPart::GoodCup,
            PartPose::new(15.0, -10.0, 0.0),
            WorldPose::new(-45.0, 5.0, 200.0, 0.3),
        ),
        (
            LibraryPart::ComplexPolygon,
            PartPose::new(-20.0, 30.0, 0.7),
            WorldPose::new(-50.0, 20.0, 180.0, -0.4),
        ),
        (
            LibraryPart::Brace,
            PartPose::new(10.0, 10.0, -1.1),
            WorldPose::new(-30.0, 0.0, 220.0, 1.2),
        ),
        (
            LibraryPart::Sleeve,
            PartPose::new(5.0, -5.0, 0.0),
            WorldPose::new(-30.0, -10.0, 150.0, 0.0),
        ),
        (
            LibraryPart::BadlyCrushedCup,
            PartPose::new(-10.0, 0.0, 2.0),
            WorldPose::new(22.0, -20.0, 140.0, 2.5),
        ),
    ];
    for (lp, pose, tool) in cases {
        let (du, dv) = centroid_error(lp, pose, tool);
        assert!(
            du.abs() < 0.5 && dv.abs() < 0.5,
            "{}: centroid off by ({du:.3}, {dv:.3}) px",
            lp.name()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    #[test]
    fn blob_centroid_matches_projection_over_random_poses(
        px in -40.0f64..40.0, py in -40.0f64..40.0, pt in -3.0f64..3.0,
        dx in -25.0f64..25.0, dy in -25.0f64..25.0, z in 130.0f64..260.0, th in -3.0f64..3.0,
    ) {
        // Keep the camera (40 mm along the tool's x axis) near the part.
        let tool = WorldPose::new(px + dx - 40.0 * th.cos(), py + dy - 40.0 * th.sin(), z, th);
        let (du, dv) = centroid_error(LibraryPart::SquareBlock, PartPose::new(px, py, pt), tool);
        prop_assert!(du.abs() < 0.5 && dv.abs() < 0.5, "({du}, {dv})");
    }
}

#[test]
fn walls_show_on_the_side_facing_the_camera_with_their_perspective_width() {
    // A 40 mm block 60..100 mm along +x from the camera's nadir: the camera
    // sees its −x wall, between the top face and the image centre.
    let cell = SimCell::new(SimConfig::ideal(), 3).unwrap();
    let block = LibraryPart::SquareBlock.part();
    let (gray, h) = (f64::from(block.gray()), block.height());
    let tool = WorldPose::new(-40.0, 0.0, 150.0, 0.0);
    cell.place_part(block, PartPose::new(80.0, 0.0, 0.0))
        .unwrap();
    cell.arm().move_to(tool).unwrap();
    let img = cell.eye_camera().capture().unwrap().image;
    let cam = cell.true_eye_camera();
    let t = cell.true_arm_pose();
    let (u_top, v_row) = cam.project(&t, &Point3::new(60.0, 0.0, h)).unwrap();
    let (u_bottom, _) = cam.project(&t, &Point3::new(60.0, 0.0, 0.0)).unwrap();
    let (u_far, _) = cam.project(&t, &Point3::new(100.0, 0.0, h)).unwrap();
    let wall = 0.8 * gray;
    let row = v_row.round() as u32;
    let is_wall = |u: u32| (f64::from(img.get_pixel(u, row)[0]) - wall).abs() < 3.0;
    let near: usize = (0..img.width())
        .filter(|&u| f64::from(u) < u_top && is_wall(u))
        .count();
    let far: usize = (0..img.width())
        .filter(|&u| f64::from(u) > u_far && is_wall(u))
        .count();
    let expected = u_top - u_bottom;
    assert!(expected > 10.0, "test geometry: wall {expected} px");
    assert!(
        (near as f64 - expected).abs() <= 1.5,
        "near wall {near} px, expected {expected:.2}"
    );
    assert_eq!(far, 0, "no wall on the far side");
}

#[test]
fn the_part_is_brighter_than_the_table_and_its_edges_are_anti_aliased() {
    let cell = SimCell::new(SimConfig::ideal(), 3).unwrap();
    let cup = LibraryPart::GoodCup.part();
    let gray = cup.gray();
    cell.place_part(cup, PartPose::new(0.0, 0.0, 0.0)).unwrap();
    cell.arm()
        .move_to(WorldPose::new(-40.0, 0.0, 160.0, 0.0))
        .unwrap();
    let img = cell.eye_camera().capture().unwrap().image;
    let table = cell.config().table.gray;
    let centre = img.get_pixel(320, 240)[0];
    assert_eq!(centre, gray);
    assert_eq!(img.get_pixel(5, 5)[0], table);
    // Intermediate values exist only along the edge.
    let mixed = img
        .pixels()
        .filter(|p| p[0] > table + 5 && p[0] < gray - 5)
        .count();
    assert!(mixed > 100, "{mixed} anti-aliased pixels");
}

#[test]
fn noise_has_the_configured_sigma_and_the_lighting_gradient_its_direction() {
    let mut cfg = SimConfig::ideal();
    cfg.eye.noise_sigma = 3.0;
    let cell = SimCell::new(cfg, 11).unwrap();
    let img = cell.eye_camera().capture().unwrap().image;
    let vals: Vec<f64> = img.pixels().map(|p| f64::from(p[0])).collect();
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64).sqrt();
    // Rounding to integers adds 1/12 to the variance.
    let expected = (9.0f64 + 1.0 / 12.0).sqrt();
    assert!((sd - expected).abs() < 0.1, "σ = {sd}, expected {expected}");
    assert!((mean - 70.0).abs() < 0.1, "mean {mean}");

    // Default lighting: darker towards world +x; at θ = 0 image u runs along +x.
    let lit = SimCell::new(SimConfig::default(), 11).unwrap();
    let img = lit.eye_camera().capture().unwrap().image;
    let column_mean = |u: u32| {
        (0..480)
            .map(|v| f64::from(img.get_pixel(u, v)[0]))
            .sum::<f64>()
            / 480.0
    };
    let (left, right) = (column_mean(10), column_mean(630));
    // The gradient is −0.08 per 100 mm; the view spans (630 − 10)·z/f mm.
    assert!(left > right + 3.0, "left {left}, right {right}");
}

fn gripper_bottom_and_part_top(cell: &SimCell, h: f64, part_pose: PartPose) -> (f64, f64) {
    let cfg = cell.config();
    let cam = cfg.side.camera;
    let g = &cfg.gripper;
    let t = cell.true_arm_pose();
    let d = [t.theta.cos(), t.theta.sin()];
    let e = [-d[1], d[0]];
    let mut bottom = f64::MIN;
    for sign in [1.0, -1.0] {
        let c = cell.gripper_opening() / 2.0 + g.finger_depth / 2.0;
        for sa in [-1.0, 1.0] {
            for sb in [-1.0, 1.0] {
                let x = t.x
                    + sign * c * d[0]
                    + sa * g.finger_depth / 2.0 * d[0]
                    + sb * g.finger_width / 2.0 * e[0];
                let y = t.y
                    + sign * c * d[1]
                    + sa * g.finger_depth / 2.0 * d[1]
                    + sb * g.finger_width / 2.0 * e[1];
                bottom = bottom.max(cam.project(&Point3::new(x, y, t.z)).unwrap().1);
            }
        }
    }
    let part = cell.parts()[0].part.clone();
    let (c, s) = (part_pose.theta.cos(), part_pose.theta.sin());
    let top = part
        .outline()
        .outer()
        .iter()
        .map(|p| {
            let (x, y) = (
                part_pose.x + c * p[0] - s * p[1],
                part_pose.y + s * p[0] + c * p[1],
            );
            cam.project(&Point3::new(x, y, h)).unwrap().1
        })
        .fold(f64::MAX, f64::min);
    (bottom, top)
}

#[test]
fn side_camera_gap_w_follows_the_geometry_as_z_changes() {
    let cell = SimCell::new(SimConfig::ideal(), 5).unwrap();
    let cup = LibraryPart::GoodCup.part();
    let h = cup.height();
    let pose = PartPose::new(0.0, 0.0, 0.0);
    cell.place_part(cup, pose).unwrap();
    let mut arm = cell.arm();
    let mut side = cell.side_camera();
    let mut measured = Vec::new();
    for z in [90.0, 120.0, 150.0, 180.0, 220.0] {
        arm.move_to(WorldPose::new(0.0, 0.0, z, std::f64::consts::FRAC_PI_2))
            .unwrap();
        let img = side.capture().unwrap().image;
        let w = side_gap(&img, 120).expect("gripper and part blobs");
        let (bottom, top) = gripper_bottom_and_part_top(&cell, h, pose);
        let expected = top - bottom;
        // Whole rows against sub-pixel edges: at most a pixel at each end.
        assert!(
            (w - expected).abs() <= 1.5,
            "z {z}: w {w}, geometry {expected:.2}"
        );
        measured.push((z, w));
    }
    // Away from the camera's height the gap grows by f/depth px per mm (1.5 at 600 mm).
    let (z0, w0) = measured[0];
    let (z1, w1) = measured[measured.len() - 1];
    let slope = (w1 - w0) / (z1 - z0);
    assert!((slope - 1.5).abs() < 0.1, "dw/dz = {slope}");
}

#[test]
fn side_frame_is_bright_objects_on_dark_with_the_gripper_touching_the_top() {
    let cell = SimCell::new(SimConfig::default(), 5).unwrap();
    cell.place_part(LibraryPart::Plug.part(), PartPose::new(20.0, 10.0, 0.3))
        .unwrap();
    let img = cell.side_camera().capture().unwrap().image;
    let found = blobs(&img, 100);
    assert_eq!(found.len(), 2, "gripper and part only: {found:?}");
    let gripper = found
        .iter()
        .find(|b| b.touches_top())
        .expect("gripper blob");
    let part = found.iter().find(|b| !b.touches_top()).expect("part blob");
    assert!(part.top > gripper.bottom);
    // The table is dark: nothing bright below the part's bottom.
    assert!(
        img.rows()
            .skip(part.bottom as usize + 2)
            .flatten()
            .all(|p| p[0] < 60)
    );
}

#[test]
fn same_seed_gives_the_same_bytes_and_cameras_do_not_disturb_each_other() {
    let run = |seed: u64, extra_side: bool| {
        let cell = SimCell::new(SimConfig::default(), seed).unwrap();
        cell.place_part(LibraryPart::DentedCup.part(), PartPose::new(5.0, 5.0, 1.0))
            .unwrap();
        let mut arm = cell.arm();
        let mut eye = cell.eye_camera();
        let mut side = cell.side_camera();
        let first = eye.capture().unwrap().image;
        if extra_side {
            side.capture().unwrap();
        }
        arm.move_to(WorldPose::new(-30.0, 5.0, 170.0, 0.2)).unwrap();
        let second = eye.capture().unwrap().image;
        let side_frame = side.capture().unwrap().image;
        (
            first.into_raw(),
            second.into_raw(),
            side_frame.into_raw(),
            cell.true_arm_pose(),
        )
    };
    let a = run(42, false);
    let b = run(42, false);
    assert_eq!(a, b);
    let c = run(42, true);
    assert_eq!(a.0, c.0);
    assert_eq!(a.1, c.1);
    assert_eq!(a.3, c.3);
    let d = run(43, false);
    assert_ne!(a.0, d.0);
    assert_ne!(a.3, d.3);
}

#[test]
fn a_frame_keeps_no_trace_of_the_previous_one() {
    let cell = SimCell::new(SimConfig::ideal(), 3).unwrap();
    let id = cell
        .place_part(LibraryPart::Brace.part(), PartPose::new(0.0, 0.0, 0.5))
        .unwrap();
    cell.arm()
        .move_to(WorldPose::new(-40.0, 0.0, 160.0, 0.0))
        .unwrap();
    let (mut eye, mut side) = (cell.eye_camera(), cell.side_camera());
    let with_part = eye.capture().unwrap().image;
    let side_with = side.capture().unwrap().image;
    let table = cell.config().table.gray;
    assert!(with_part.pixels().any(|p| p[0] != table));
    cell.remove_part(id).unwrap();
    let empty = eye.capture().unwrap().image;
    assert!(empty.pixels().all(|p| p[0] == table));
    // The side view keeps the gripper and loses the part.
    let side_without = side.capture().unwrap().image;
    assert_eq!(blobs(&side_with, 100).len(), 2);
    assert_eq!(blobs(&side_without, 100).len(), 1);
    let fresh = SimCell::new(SimConfig::ideal(), 3).unwrap();
    fresh
        .arm()
        .move_to(WorldPose::new(-40.0, 0.0, 160.0, 0.0))
        .unwrap();
    assert_eq!(fresh.side_camera().capture().unwrap().image, side_without);
}
