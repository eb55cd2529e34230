//! Property tests on every public entry point: no input panics, and what
//! comes back is consistent with what went in.

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use vgr_hal::{Arm, Camera, Error as _, ErrorKind, GripOutcome, Gripper, WorldPose};
use vgr_sim::{
    CameraFaults, Faults, LibraryPart, Nudge, Occlusion, Outline, Part, PartClass, PartLocation,
    PartPose, SimCell, SimConfig, SimError,
};

fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -300.0f64..300.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

fn library_part() -> impl Strategy<Value = LibraryPart> {
    (0..LibraryPart::ALL.len()).prop_map(|i| LibraryPart::ALL[i])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn outlines_from_any_points_are_valid_or_a_typed_error(
        pts in prop::collection::vec((coord(), coord()), 0..12),
    ) {
        let v: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        match Outline::polygon(v) {
            Ok(o) => {
                prop_assert!(o.area() > 0.0 && o.perimeter() > 0.0);
                prop_assert!(o.outer().iter().all(|p| p[0].is_finite() && p[1].is_finite()));
                prop_assert!(o.compactness() >= 1.0 - 1e-9, "isoperimetric inequality");
            }
            Err(e) => {
                let typed = matches!(e, SimError::InvalidOutline(_));
                prop_assert!(typed, "{}", e);
            }
        }
    }

    #[test]
    fn parts_need_a_positive_finite_height(h in prop_oneof![-10.0f64..200.0, Just(f64::NAN)]) {
        let o = LibraryPart::SquareBlock.part().outline().clone();
        let r = Part::new("p", o, h, 128, PartClass::Workpiece);
        prop_assert_eq!(r.is_ok(), h.is_finite() && h > 0.0);
    }

    #[test]
    fn placing_a_part_succeeds_exactly_when_it_lies_on_the_table(
        lp in library_part(), x in coord(), y in coord(), t in -7.0f64..7.0,
    ) {
        let cell = SimCell::new(SimConfig::default(), 1).unwrap();
        let part = lp.part();
        let cfg = cell.config();
        match cell.place_part(part.clone(), PartPose::new(x, y, t)) {
            Ok(id) => {
                let s = cell.part(id).unwrap();
                prop_assert_eq!(s.location, PartLocation::Table);
                let (c, sn) = (t.cos(), t.sin());
                for p in part.outline().outer() {
                    let (wx, wy) = (x + c * p[0] - sn * p[1], y + sn * p[0] + c * p[1]);
                    prop_assert!(wx.abs() <= cfg.table.half_x && wy.abs() <= cfg.table.half_y);
                    prop_assert!(!cfg.bins.iter().any(|b| b.contains(wx, wy)));
                }
            }
            Err(e) => {
                let typed = matches!(e, SimError::OffTable { .. } | SimError::NotFinite { .. });
                prop_assert!(typed, "{}", e);
                prop_assert!(cell.parts().is_empty());
            }
        }
    }

    #[test]
    fn the_arm_moves_exactly_when_the_target_is_in_the_workspace(
        x in coord(), y in coord(), z in -50.0f64..400.0, t in -4.0f64..4.0,
    ) {
        let cell = SimCell::new(SimConfig::default(), 2).unwrap();
        let mut arm = cell.arm();
        let before = (arm.pose().unwrap(), cell.true_arm_pose());
        let target = WorldPose::new(x, y, z, t);
        let inside = cell.config().arm.workspace.contains(&target);
        match arm.move_to(target) {
            Ok(()) => {
                prop_assert!(inside);
                prop_assert_eq!(arm.pose().unwrap(), target);
                let truth = cell.true_arm_pose();
                prop_assert!((truth.x - target.x).abs() < 5.0 && (truth.z - target.z).abs() < 5.0);
            }
            Err(e) => {
                prop_assert!(!inside);
                let expected = if target.is_finite() { ErrorKind::OutOfWorkspace } else { ErrorKind::Other };
                prop_assert_eq!(e.kind(), expected);
                prop_assert_eq!((arm.pose().unwrap(), cell.true_arm_pose()), before);
            }
        }
    }

    #[test]
    fn grasps_anywhere_near_a_part_are_consistent(
        lp in library_part(), t in -3.0f64..3.0,
        dx in -60.0f64..60.0, dy in -60.0f64..60.0, z in 0.0f64..80.0, th in -3.1f64..3.1,
    ) {
        let cell = SimCell::new(SimConfig::default(), 3).unwrap();
        let id = cell.place_part(lp.part(), PartPose::new(0.0, 0.0, t)).unwrap();
        cell.arm().move_to(WorldPose::new(dx, dy, z, th)).unwrap();
        let g = cell.config().gripper;
        match cell.gripper().close().unwrap() {
            GripOutcome::Holding { width_mm } => {
                prop_assert!(width_mm >= g.min_opening && width_mm <= g.max_opening);
                prop_assert_eq!(cell.held_part().unwrap().id, id);
                prop_assert!(cell.true_arm_pose().z < lp.part().height());
                // Releasing puts it back on the table under the tool.
                cell.gripper().open().unwrap();
                let s = cell.part(id).unwrap();
                prop_assert_eq!(s.location, PartLocation::Table);
                let tool = cell.true_arm_pose();
                prop_assert!(((s.pose.x - tool.x).powi(2) + (s.pose.y - tool.y).powi(2)).sqrt() < 60.0);
            }
            GripOutcome::Empty => {
                prop_assert!(cell.held_part().is_none());
                prop_assert_eq!(cell.part(id).unwrap().pose, PartPose::new(0.0, 0.0, t));
            }
        }
    }

    #[test]
    fn frames_have_the_camera_size_and_increasing_sequence_numbers(
        lp in library_part(), x in -150.0f64..150.0, y in -150.0f64..150.0,
        z in 0.0f64..320.0, th in -3.1f64..3.1,
    ) {
        let cell = SimCell::new(SimConfig::default(), 4).unwrap();
        cell.place_part(lp.part(), PartPose::new(0.0, 0.0, 0.0)).unwrap();
        cell.arm().move_to(WorldPose::new(x, y, z, th)).unwrap();
        let (mut eye, mut side) = (cell.eye_camera(), cell.side_camera());
        let a = eye.capture().unwrap();
        let b = eye.capture().unwrap();
        prop_assert_eq!(a.image.dimensions(), (640, 480));
        prop_assert!(b.sequence > a.sequence && b.timestamp > a.timestamp);
        prop_assert_eq!(side.capture().unwrap().image.dimensions(), (640, 480));
    }

    #[test]
    fn configs_with_bad_numbers_are_refused_not_panicked_on(
        v in prop_oneof![Just(f64::NAN), Just(-1.0), Just(0.0), Just(f64::INFINITY), 0.1f64..1000.0],
        which in 0usize..8,
    ) {
        let mut cfg = SimConfig::default();
        match which {
            0 => cfg.table.half_x = v,
            1 => cfg.eye.noise_sigma = v,
            2 => cfg.eye.camera.focal_px = v,
            3 => cfg.side.camera.focal_px = v,
            4 => cfg.arm.noise_mm = v,
            5 => cfg.gripper.max_opening = v,
            6 => cfg.gripper.friction = v,
            _ => cfg.faults.eye.drop_probability = v,
        }
        if let Ok(cell) = SimCell::new(cfg, 5) {
            prop_assert!(cell.eye_camera().capture().is_ok() || which == 7);
        }
    }
}

fn knob() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.0f64..1.0,
        1 => -1.0f64..0.0,
        1 => 1.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn outlines_with_random_holes_are_valid_or_a_typed_error(
        hole_pts in prop::collection::vec(
            prop::collection::vec((-30.0f64..30.0, -30.0f64..30.0), 0..6), 0..3),
    ) {
        let outer = LibraryPart::SquareBlock.part().outline().outer().to_vec();
        let outer_area = Outline::polygon(outer.clone()).unwrap().area();
        let holes: Vec<Vec<[f64; 2]>> = hole_pts
            .iter()
            .map(|h| h.iter().map(|&(x, y)| [x, y]).collect())
            .collect();
        match Outline::new(outer, holes.clone()) {
            Ok(o) => {
                prop_assert_eq!(o.holes().len(), holes.len());
                prop_assert!(o.area() > 0.0 && o.area() < outer_area + 1e-9);
                let c = o.centroid();
                prop_assert!(c[0].is_finite() && c[1].is_finite());
                // Every hole lies strictly inside the 40 mm square.
                for h in o.holes() {
                    prop_assert!(h.iter().all(|p| p[0].abs() < 20.0 && p[1].abs() < 20.0));
                }
            }
            Err(e) => {
                let typed = matches!(e, SimError::InvalidOutline(_));
                prop_assert!(typed, "{}", e);
            }
        }
    }

    #[test]
    fn any_fault_knobs_are_refused_or_run_without_panic(
        drop_p in knob(), burst_p in knob(), burst_sigma in knob(),
        dropped in prop::collection::vec(0u64..6, 0..3),
        vanish in prop::option::of(0u64..5),
        fault_at in prop::option::of(0u64..5),
        rect in prop::array::uniform4(prop_oneof![-100.0f64..800.0, Just(f64::NAN)]),
        nudge in prop::option::of((0u64..5, -50.0f64..50.0, knob())),
    ) {
        let cell = SimCell::new(SimConfig::default(), 8).unwrap();
        cell.place_part(LibraryPart::Plug.part(), PartPose::new(0.0, 0.0, 0.0)).unwrap();
        let faults = Faults {
            eye: CameraFaults { dropped, drop_probability: drop_p, burst_probability: burst_p, burst_sigma, ..Default::default() },
            side: CameraFaults { drop_probability: drop_p, ..Default::default() },
            vanish_at_eye_capture: vanish,
            occlusion: Some(Occlusion { from_capture: 1, rect, gray: 7 }),
            arm_fault_at_move: fault_at,
            nudge: nudge.map(|(at_move, dx, dtheta)| Nudge { at_move, dx, dy: 0.0, dtheta }),
        };
        let valid = (0.0..=1.0).contains(&drop_p) && (0.0..=1.0).contains(&burst_p)
            && burst_sigma.is_finite() && burst_sigma >= 0.0
            && rect.iter().all(|v| v.is_finite())
            && nudge.is_none_or(|(_, _, t)| t.is_finite());
        match cell.set_faults(faults) {
            Ok(()) => {
                prop_assert!(valid);
                let (mut eye, mut side, mut arm) = (cell.eye_camera(), cell.side_camera(), cell.arm());
                for k in 1..=4u64 {
                    match eye.capture() {
                        Ok(f) => prop_assert_eq!(f.sequence, k),
                        Err(e) => prop_assert_eq!(e.kind(), ErrorKind::Timeout),
                    }
                    let _ = side.capture();
                    match arm.move_to(WorldPose::new(0.0, 0.0, 150.0, 0.0)) {
                        Ok(()) => prop_assert!(fault_at != Some(k)),
                        Err(e) => {
                            prop_assert_eq!(fault_at, Some(k));
                            prop_assert_eq!(e.kind(), ErrorKind::Fault);
                        }
                    }
                }
            }
            Err(e) => {
                prop_assert!(!valid, "{}", e);
                let typed = matches!(e, SimError::InvalidConfig { .. } | SimError::NotFinite { .. });
                prop_assert!(typed, "{}", e);
            }
        }
    }
}
