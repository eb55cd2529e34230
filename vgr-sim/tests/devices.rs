//! The arm, the gripper, the scene and the fault knobs.

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

mod common;

use std::f64::consts::FRAC_PI_2;

use vgr_hal::{Arm, Camera, Error as _, ErrorKind, GripOutcome, Gripper, Opening, WorldPose};
use vgr_sim::{
    CameraFaults, Faults, GraspReason, LibraryPart, Nudge, Occlusion, Outline, Part, PartClass,
    PartLocation, PartPose, SimCell, SimConfig, SimError,
};

fn ideal() -> SimCell {
    SimCell::new(SimConfig::ideal(), 9).unwrap()
}

// ---- arm -----------------------------------------------------------------

#[test]
fn a_move_outside_the_workspace_is_refused_and_nothing_moves() {
    let cell = SimCell::new(SimConfig::default(), 1).unwrap();
    let mut arm = cell.arm();
    let (before_truth, before_enc, before_t) =
        (cell.true_arm_pose(), arm.pose().unwrap(), cell.time());
    for bad in [
        WorldPose::new(500.0, 0.0, 100.0, 0.0),
        WorldPose::new(0.0, -300.0, 100.0, 0.0),
        WorldPose::new(0.0, 0.0, -1.0, 0.0),
        WorldPose::new(0.0, 0.0, 100.0, 4.0),
    ] {
        let err = arm.move_to(bad).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::OutOfWorkspace, "{err}");
    }
    let err = arm
        .move_to(WorldPose::new(f64::NAN, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert!(matches!(err, SimError::NotFinite { .. }));
    assert_eq!(cell.true_arm_pose(), before_truth);
    assert_eq!(arm.pose().unwrap(), before_enc);
    assert_eq!(cell.time(), before_t);
}

#[test]
fn the_arm_reports_its_encoders_but_lands_with_scale_offset_and_noise() {
    let cfg = SimConfig::default();
    let (scale, offset, sigma) = (cfg.arm.scale, cfg.arm.offset, cfg.arm.noise_mm);
    let cell = SimCell::new(cfg, 2).unwrap();
    let mut arm = cell.arm();
    let mut residuals = Vec::new();
    for k in 0..40 {
        let target = WorldPose::new(
            -100.0 + 5.0 * k as f64,
            60.0 - 3.0 * k as f64,
            150.0,
            0.01 * k as f64,
        );
        arm.move_to(target).unwrap();
        assert_eq!(arm.pose().unwrap(), target);
        let t = cell.true_arm_pose();
        let systematic = [
            scale[0] * target.x + offset.dx,
            scale[1] * target.y + offset.dy,
        ];
        residuals.push(t.x - systematic[0]);
        residuals.push(t.y - systematic[1]);
        // The systematic part is much larger than the noise at the workspace edge.
        assert!((t.x - target.x).abs() > 0.0);
    }
    let n = residuals.len() as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let sd = (residuals.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(
        mean.abs() < 3.0 * sigma / n.sqrt() + 1e-3,
        "noise mean {mean}"
    );
    assert!(
        (sd - sigma).abs() < 0.35 * sigma,
        "noise σ {sd}, configured {sigma}"
    );
}

#[test]
fn one_look_and_move_iteration_takes_about_two_thirds_of_a_second() {
    let cell = SimCell::new(SimConfig::default(), 2).unwrap();
    let (mut eye, mut side, mut arm) = (cell.eye_camera(), cell.side_camera(), cell.arm());
    let t0 = cell.time();
    eye.capture().unwrap();
    side.capture().unwrap();
    arm.move_to(WorldPose::new(10.0, 0.0, 180.0, 0.0)).unwrap();
    let dt = (cell.time() - t0).as_secs_f64();
    assert!((dt - 1.0 / 1.5).abs() < 0.01, "iteration {dt} s");
    let f = eye.capture().unwrap();
    assert_eq!(f.timestamp, Some(cell.time()));
}

// ---- gripper -------------------------------------------------------------

fn cup_cell() -> (SimCell, vgr_sim::PartId) {
    let cell = ideal();
    let id = cell
        .place_part(LibraryPart::GoodCup.part(), PartPose::new(20.0, -10.0, 0.0))
        .unwrap();
    (cell, id)
}

#[test]
fn a_centred_grasp_on_the_cup_holds_it_at_its_diameter() {
    let (cell, id) = cup_cell();
    let (mut arm, mut gripper) = (cell.arm(), cell.gripper());
    arm.move_to(WorldPose::new(20.0, -10.0, 25.0, 0.7)).unwrap();
    let outcome = gripper.close().unwrap();
    let GripOutcome::Holding { width_mm } = outcome else {
        panic!("expected a hold, got {outcome:?} ({:?})", cell.last_grasp());
    };
    // The 180-gon's width through its centre lies between its inner and outer radius.
    assert!(
        width_mm <= 70.0 && width_mm >= 70.0 * (std::f64::consts::PI / 180.0).cos(),
        "{width_mm}"
    );
    assert_eq!(cell.held_part().unwrap().id, id);
    // The part rides with the tool.
    arm.move_to(WorldPose::new(60.0, 30.0, 120.0, 0.7)).unwrap();
    let held = cell.part(id).unwrap();
    assert!((held.pose.x - 60.0).abs() < 1e-6 && (held.pose.y - 30.0).abs() < 1e-6);
    assert!(
        (held.elevation - 95.0).abs() < 1e-6,
        "lifted with the tool: {}",
        held.elevation
    );
}

#[test]
fn an_off_centre_grasp_on_a_round_cup_slips_outside_the_friction_cone() {
    // Contacts e mm off the cup's diameter have normals asin(e / r) off the
    // grasp axis; μ = 0.5 gives a cone of atan 0.5 = 26.6°, i.e. e < 15.7 mm.
    for (offset, holds) in [(10.0, true), (14.0, true), (18.0, false), (25.0, false)] {
        let (cell, _) = cup_cell();
        // θ = 0: the grasp axis is world x; shift the tool across it (y).
        cell.arm()
            .move_to(WorldPose::new(20.0, -10.0 + offset, 25.0, 0.0))
            .unwrap();
        let outcome = cell.gripper().close().unwrap();
        assert_eq!(
            outcome.is_holding(),
            holds,
            "offset {offset}: {:?}",
            cell.last_grasp()
        );
        if !holds {
            let Some(report) = cell.last_grasp() else {
                panic!("report")
            };
            let GraspReason::Slipped {
                angle_plus, limit, ..
            } = report.reason
            else {
                panic!("{report:?}")
            };
            let expected = (offset / 35.0f64).asin();
            assert!(
                (angle_plus - expected).abs() < 0.02,
                "{angle_plus} vs {expected}"
            );
            assert!((limit - 0.5f64.atan()).abs() < 1e-12);
            assert!(cell.held_part().is_none());
        }
    }
    // More friction holds the 18 mm grasp.
    let mut cfg = SimConfig::ideal();
    cfg.gripper.friction = 0.8;
    let cell = SimCell::new(cfg, 1).unwrap();
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    cell.arm()
        .move_to(WorldPose::new(0.0, 18.0, 25.0, 0.0))
        .unwrap();
    assert!(cell.gripper().close().unwrap().is_holding());
}

#[test]
fn fingers_coming_down_on_the_part_are_a_collision_and_nothing_is_held() {
    // The brace's 100 mm leg is longer than the 90 mm opening.
    let cell = ideal();
    let brace = LibraryPart::Brace.part();
    cell.place_part(brace, PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    let leg_y = cell
        .part(vgr_sim::PartId(1))
        .unwrap()
        .part
        .outline()
        .outer()[0][1]
        + 9.0;
    cell.arm()
        .move_to(WorldPose::new(0.0, leg_y, 3.0, 0.0))
        .unwrap();
    assert_eq!(cell.gripper().close().unwrap(), GripOutcome::Empty);
    assert!(matches!(
        cell.last_grasp().unwrap().reason,
        GraspReason::FingerCollision { .. }
    ));
    // Across the leg (θ = 90°) the same spot is a good grasp of width 18 mm.
    let mut gripper = cell.gripper();
    gripper.open().unwrap();
    cell.arm()
        .move_to(WorldPose::new(0.0, leg_y, 3.0, FRAC_PI_2))
        .unwrap();
    match gripper.close().unwrap() {
        GripOutcome::Holding { width_mm } => assert!((width_mm - 18.0).abs() < 1e-9),
        other => panic!("{other:?}: {:?}", cell.last_grasp()),
    }
}

#[test]
fn jaws_pre_shaped_narrower_come_down_clear_of_a_neighbour_the_open_ones_land_on() {
    // Two 40 mm blocks 15 mm apart along x: with the jaws fully open (90 mm)
    // a finger spans 45..55 mm from the tool point, on the neighbour
    // (35..75 mm); pre-shaped to 46 mm it spans 23..33 mm, in the gap.
    let place = || {
        let cell = ideal();
        let block = || LibraryPart::SquareBlock.part();
        let id = cell
            .place_part(block(), PartPose::new(0.0, 0.0, 0.0))
            .unwrap();
        let neighbour = cell
            .place_part(block(), PartPose::new(55.0, 0.0, 0.0))
            .unwrap();
        cell.arm()
            .move_to(WorldPose::new(0.0, 0.0, 3.0, 0.0))
            .unwrap();
        (cell, id, neighbour)
    };
    let (cell, _, neighbour) = place();
    assert_eq!(cell.gripper().close().unwrap(), GripOutcome::Empty);
    assert_eq!(
        cell.last_grasp().unwrap().reason,
        GraspReason::FingerCollision { part: neighbour }
    );
    let (cell, id, _) = place();
    let mut gripper = cell.gripper();
    assert_eq!(
        gripper.open_to(46.0).unwrap(),
        Opening::Width { width_mm: 46.0 }
    );
    assert!((cell.gripper_opening() - 46.0).abs() < 1e-12);
    match gripper.close().unwrap() {
        GripOutcome::Holding { width_mm } => assert!((width_mm - 40.0).abs() < 1e-9),
        other => panic!("{other:?}: {:?}", cell.last_grasp()),
    }
    assert_eq!(cell.held_part().map(|p| p.id), Some(id));
    // Opening to a width lets go, like open(); widths outside the range
    // clamp to it, and a width that is not finite is refused.
    assert_eq!(
        gripper.open_to(500.0).unwrap(),
        Opening::Width { width_mm: 90.0 }
    );
    assert!(cell.held_part().is_none());
    assert_eq!(
        gripper.open_to(0.0).unwrap(),
        Opening::Width { width_mm: 5.0 }
    );
    assert!(matches!(
        gripper.open_to(f64::NAN),
        Err(SimError::NotFinite { .. })
    ));
    assert!((cell.gripper_opening() - 5.0).abs() < 1e-12);
}

#[test]
fn the_gripper_body_cannot_pass_through_a_tall_part() {
    // The 58 mm cup between 90 mm-open jaws clears both fingers, but with the
    // fingertips at z the 45 mm fingers end (and the 70 mm-wide body starts)
    // at z + 45: below the cup's top for z < 13, so the body sits on the cup.
    let g = SimConfig::ideal().gripper;
    let h = LibraryPart::GoodCup.part().height();
    for (z, holds) in [(5.0, false), (12.0, false), (14.0, true), (25.0, true)] {
        let (cell, id) = cup_cell();
        cell.arm()
            .move_to(WorldPose::new(20.0, -10.0, z, 0.0))
            .unwrap();
        let outcome = cell.gripper().close().unwrap();
        assert_eq!(
            outcome.is_holding(),
            holds,
            "z {z} (body bottom {}, cup top {h}): {:?}",
            z + g.finger_length,
            cell.last_grasp()
        );
        if !holds {
            assert_eq!(
                cell.last_grasp().unwrap().reason,
                GraspReason::FingerCollision { part: id }
            );
            assert!(cell.held_part().is_none());
        }
    }
}

#[test]
fn closing_above_the_part_or_beside_it_grips_nothing() {
    let (cell, _) = cup_cell();
    cell.arm()
        .move_to(WorldPose::new(20.0, -10.0, 70.0, 0.0))
        .unwrap();
    assert_eq!(cell.gripper().close().unwrap(), GripOutcome::Empty);
    assert_eq!(cell.last_grasp().unwrap().reason, GraspReason::AboveParts);
    let mut g = cell.gripper();
    g.open().unwrap();
    cell.arm()
        .move_to(WorldPose::new(150.0, 100.0, 20.0, 0.0))
        .unwrap();
    assert_eq!(g.close().unwrap(), GripOutcome::Empty);
    assert_eq!(
        cell.last_grasp().unwrap().reason,
        GraspReason::NothingBetweenJaws
    );
}

#[test]
fn opening_drops_the_part_at_its_position_or_into_a_bin() {
    let (cell, id) = cup_cell();
    let (mut arm, mut gripper) = (cell.arm(), cell.gripper());
    arm.move_to(WorldPose::new(20.0, -10.0, 25.0, 0.0)).unwrap();
    assert!(gripper.close().unwrap().is_holding());
    arm.move_to(WorldPose::new(-50.0, 40.0, 25.0, 0.5)).unwrap();
    gripper.open().unwrap();
    let s = cell.part(id).unwrap();
    assert_eq!(s.location, PartLocation::Table);
    assert!((s.pose.x + 50.0).abs() < 1e-9 && (s.pose.y - 40.0).abs() < 1e-9);
    assert!((s.pose.theta - 0.5).abs() < 1e-9 && s.elevation == 0.0);
    assert!((cell.gripper_opening() - cell.config().gripper.max_opening).abs() < 1e-12);

    // Pick it again and drop it over the accept bin.
    arm.move_to(WorldPose::new(-50.0, 40.0, 25.0, 0.0)).unwrap();
    assert!(gripper.close().unwrap().is_holding());
    let bin = cell.config().bins[0].clone();
    arm.move_to(WorldPose::new(bin.center[0], bin.center[1], 80.0, 0.0))
        .unwrap();
    gripper.open().unwrap();
    assert_eq!(cell.bin_contents(&bin.name).len(), 1);
    assert!(cell.parts_on_table().is_empty());
    // A part in a bin is out of sight.
    let img = cell.side_camera().capture().unwrap().image;
    assert_eq!(common::blobs(&img, 100).len(), 1, "only the gripper");
}

// ---- scene and bad input ---------------------------------------------------

#[test]
fn parts_off_the_table_on_a_bin_or_at_nan_are_typed_errors() {
    let cell = ideal();
    let cup = LibraryPart::GoodCup.part();
    assert!(matches!(
        cell.place_part(cup.clone(), PartPose::new(240.0, 0.0, 0.0)),
        Err(SimError::OffTable { .. })
    ));
    assert!(matches!(
        cell.place_part(cup.clone(), PartPose::new(0.0, -170.0, 0.0)),
        Err(SimError::OffTable { .. })
    ));
    assert!(matches!(
        cell.place_part(cup.clone(), PartPose::new(f64::NAN, 0.0, 0.0)),
        Err(SimError::NotFinite { .. })
    ));
    assert!(cell.parts().is_empty());
    assert!(matches!(
        cell.remove_part(vgr_sim::PartId(99)),
        Err(SimError::UnknownPart(99))
    ));
    let id = cell.place_part(cup, PartPose::default()).unwrap();
    assert!(matches!(
        cell.move_part(id, PartPose::new(1e6, 0.0, 0.0)),
        Err(SimError::OffTable { .. })
    ));
    cell.remove_part(id).unwrap();
    assert_eq!(cell.part(id).unwrap().location, PartLocation::Gone);
}

#[test]
fn invalid_configurations_are_refused() {
    let mut cfg = SimConfig::default();
    cfg.gripper.min_opening = 100.0;
    assert!(matches!(
        SimCell::new(cfg, 0),
        Err(SimError::InvalidConfig { .. })
    ));
    let mut cfg = SimConfig::default();
    cfg.eye.camera.focal_px = f64::NAN;
    assert!(SimCell::new(cfg, 0).is_err());
    let mut cfg = SimConfig::default();
    cfg.arm.home.z = 1000.0;
    assert!(matches!(
        SimCell::new(cfg, 0),
        Err(SimError::InvalidConfig { .. })
    ));
    let mut cfg = SimConfig::default();
    cfg.faults.eye.drop_probability = 1.5;
    assert!(SimCell::new(cfg, 0).is_err());
}

#[test]
fn a_custom_part_with_a_hole_renders_and_grasps() {
    let outer = vec![[0.0, 0.0], [50.0, 0.0], [50.0, 30.0], [0.0, 30.0]];
    let hole = vec![[20.0, 10.0], [30.0, 10.0], [30.0, 20.0], [20.0, 20.0]];
    let part = Part::new(
        "frame",
        Outline::new(outer, vec![hole]).unwrap(),
        10.0,
        200,
        PartClass::Workpiece,
    )
    .unwrap();
    let cell = ideal();
    cell.place_part(part, PartPose::new(0.0, 0.0, 0.0)).unwrap();
    cell.arm()
        .move_to(WorldPose::new(0.0, 0.0, 5.0, 0.0))
        .unwrap();
    match cell.gripper().close().unwrap() {
        GripOutcome::Holding { width_mm } => assert!((width_mm - 50.0).abs() < 1e-9),
        other => panic!("{other:?}"),
    }
}

// ---- faults ----------------------------------------------------------------

#[test]
fn dropped_frames_time_out_and_leave_a_gap_in_the_sequence() {
    let mut cfg = SimConfig::default();
    cfg.faults.eye.dropped = vec![2];
    let cell = SimCell::new(cfg, 4).unwrap();
    let mut eye = cell.eye_camera();
    assert_eq!(eye.capture().unwrap().sequence, 1);
    let err = eye.capture().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Timeout);
    assert_eq!(eye.capture().unwrap().sequence, 3);
    // Every frame dropped with probability 1.
    cell.set_faults(Faults {
        side: CameraFaults {
            drop_probability: 1.0,
            ..Default::default()
        },
        ..Default::default()
    })
    .unwrap();
    assert_eq!(
        cell.side_camera().capture().unwrap_err().kind(),
        ErrorKind::Timeout
    );
}

#[test]
fn a_noise_burst_raises_the_noise_of_that_frame_only() {
    let mut cfg = SimConfig::ideal();
    cfg.eye.noise_sigma = 1.0;
    cfg.faults.eye = CameraFaults {
        noise_bursts: vec![2],
        burst_sigma: 30.0,
        ..Default::default()
    };
    let cell = SimCell::new(cfg, 4).unwrap();
    let mut eye = cell.eye_camera();
    let sd = |img: image::GrayImage| {
        let v: Vec<f64> = img.pixels().map(|p| f64::from(p[0])).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let a = sd(eye.capture().unwrap().image);
    let b = sd(eye.capture().unwrap().image);
    let c = sd(eye.capture().unwrap().image);
    assert!(a < 1.5 && c < 1.5, "{a} {c}");
    assert!(b > 20.0, "burst σ {b}");
}

#[test]
fn a_vanishing_part_and_an_occluder_change_what_the_eye_sees() {
    let mut cfg = SimConfig::ideal();
    cfg.faults.vanish_at_eye_capture = Some(2);
    cfg.faults.occlusion = Some(Occlusion {
        from_capture: 3,
        rect: [0.0, 0.0, 100.0, 50.0],
        gray: 10,
    });
    let cell = SimCell::new(cfg, 4).unwrap();
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    cell.arm()
        .move_to(WorldPose::new(-40.0, 0.0, 160.0, 0.0))
        .unwrap();
    let mut eye = cell.eye_camera();
    assert_eq!(common::blobs(&eye.capture().unwrap().image, 150).len(), 1);
    assert!(common::blobs(&eye.capture().unwrap().image, 150).is_empty());
    assert!(cell.parts_on_table().is_empty());
    let img = eye.capture().unwrap().image;
    assert_eq!(img.get_pixel(50, 20)[0], 10);
    assert_eq!(img.get_pixel(150, 20)[0], cell.config().table.gray);
}

#[test]
fn an_arm_fault_at_a_chosen_move_stops_that_move_only() {
    let mut cfg = SimConfig::ideal();
    cfg.faults.arm_fault_at_move = Some(2);
    let cell = SimCell::new(cfg, 4).unwrap();
    let mut arm = cell.arm();
    arm.move_to(WorldPose::new(10.0, 0.0, 150.0, 0.0)).unwrap();
    let err = arm
        .move_to(WorldPose::new(20.0, 0.0, 150.0, 0.0))
        .unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Fault);
    assert_eq!(arm.pose().unwrap().x, 10.0);
    assert_eq!(cell.true_arm_pose().x, 10.0);
    arm.move_to(WorldPose::new(30.0, 0.0, 150.0, 0.0)).unwrap();
    assert_eq!(cell.true_arm_pose().x, 30.0);
}

#[test]
fn a_nudge_moves_the_part_during_the_approach() {
    let mut cfg = SimConfig::ideal();
    cfg.faults.nudge = Some(Nudge {
        at_move: 1,
        dx: 6.0,
        dy: -4.0,
        dtheta: 0.1,
    });
    let cell = SimCell::new(cfg, 4).unwrap();
    let id = cell
        .place_part(LibraryPart::Plug.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    cell.arm()
        .move_to(WorldPose::new(-40.0, 0.0, 160.0, 0.0))
        .unwrap();
    let p = cell.part(id).unwrap().pose;
    assert_eq!((p.x, p.y, p.theta), (6.0, -4.0, 0.1));
    cell.arm()
        .move_to(WorldPose::new(-40.0, 0.0, 150.0, 0.0))
        .unwrap();
    assert_eq!(cell.part(id).unwrap().pose, p);
}

#[test]
fn random_drops_and_bursts_happen_at_their_rates_and_repeat_with_the_seed() {
    // Small frames: this test is about which captures fail, not pixels.
    let mut cfg = SimConfig::ideal();
    cfg.eye.camera.width = 16;
    cfg.eye.camera.height = 12;
    cfg.side.camera.width = 16;
    cfg.side.camera.height = 12;
    cfg.eye.noise_sigma = 0.0;
    cfg.faults.eye = CameraFaults {
        drop_probability: 0.25,
        burst_probability: 0.5,
        burst_sigma: 40.0,
        ..Default::default()
    };
    let run = |seed: u64, side_too: bool| {
        let cell = SimCell::new(cfg.clone(), seed).unwrap();
        let (mut eye, mut side) = (cell.eye_camera(), cell.side_camera());
        let mut pattern = Vec::new();
        for _ in 0..400 {
            pattern.push(match eye.capture() {
                Err(e) => {
                    assert_eq!(e.kind(), ErrorKind::Timeout);
                    'd'
                }
                // Without sensor noise a plain table frame is flat: any
                // spread is the burst.
                Ok(f) if f.image.pixels().any(|p| p[0] != f.image.get_pixel(0, 0)[0]) => 'b',
                Ok(_) => '.',
            });
            if side_too {
                side.capture().unwrap();
            }
        }
        pattern
    };
    let a = run(11, false);
    let drops = a.iter().filter(|&&c| c == 'd').count();
    let bursts = a.iter().filter(|&&c| c == 'b').count();
    // 400 draws at p = 0.25: mean 100, σ ≈ 8.7; bursts among 300 delivered at 0.5.
    assert!((70..=130).contains(&drops), "{drops} drops");
    let delivered = 400 - drops;
    assert!(
        (bursts as f64 - delivered as f64 / 2.0).abs() < 0.15 * delivered as f64,
        "{bursts} bursts of {delivered}"
    );
    assert_eq!(a, run(11, false), "same seed, same faults");
    assert_eq!(
        a,
        run(11, true),
        "the side camera draws from its own stream"
    );
    assert_ne!(a, run(12, false));
}

#[test]
fn fault_and_nudge_moves_count_refused_calls_and_need_the_move_to_happen() {
    let mut cfg = SimConfig::ideal();
    cfg.faults.arm_fault_at_move = Some(2);
    cfg.faults.nudge = Some(Nudge {
        at_move: 2,
        dx: 5.0,
        dy: 0.0,
        dtheta: 0.0,
    });
    let cell = SimCell::new(cfg, 4).unwrap();
    let id = cell
        .place_part(LibraryPart::Plug.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    let mut arm = cell.arm();
    // Move 1 is refused, but counts: move 2 is the faulty one.
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, 999.0, 0.0))
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfWorkspace);
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, 150.0, 0.0))
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Fault);
    // The faulted move did not happen, so neither did the nudge.
    assert_eq!(cell.part(id).unwrap().pose, PartPose::new(0.0, 0.0, 0.0));
    assert_eq!(cell.moves(), 2);
    arm.move_to(WorldPose::new(0.0, 0.0, 150.0, 0.0)).unwrap();
    assert_eq!(cell.part(id).unwrap().pose, PartPose::new(0.0, 0.0, 0.0));
}

#[test]
fn a_vanish_at_a_dropped_capture_takes_effect_at_the_next_delivered_one() {
    let mut cfg = SimConfig::ideal();
    cfg.faults.vanish_at_eye_capture = Some(2);
    cfg.faults.eye.dropped = vec![2];
    let cell = SimCell::new(cfg, 4).unwrap();
    cell.place_part(LibraryPart::GoodCup.part(), PartPose::new(0.0, 0.0, 0.0))
        .unwrap();
    let mut eye = cell.eye_camera();
    eye.capture().unwrap();
    assert_eq!(cell.parts_on_table().len(), 1);
    assert!(eye.capture().is_err());
    assert_eq!(cell.parts_on_table().len(), 1, "nothing delivered yet");
    eye.capture().unwrap();
    assert!(cell.parts_on_table().is_empty());
    // A part placed afterwards stays.
    cell.place_part(LibraryPart::Plug.part(), PartPose::new(50.0, 0.0, 0.0))
        .unwrap();
    eye.capture().unwrap();
    assert_eq!(cell.parts_on_table().len(), 1);
}
