//! Property tests on every public entry point: no input panics, and what
//! comes back is consistent with what went in.

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use vgr_hal::{Arm, Camera, Error as _, ErrorKind, GripOutcome, Gripper, WorldPose};
use vgr_sim::{
    LibraryPart, Outline, Part, PartClass, PartLocation, PartPose, SimCell, SimConfig, SimError,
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
