//! Property tests over the cell's public entry points: no input panics, and
//! the geometric relations hold for any valid input.

use image::{GrayImage, Luma};
use nalgebra::Point3;
use proptest::prelude::*;
use vgr::cell::draw::{SequenceInput, compose_sequence, pick_frames};
use vgr::cell::{
    Calibration, CellConfig, ClassifierConfig, Grade, SearchConfig, SortingCell, classify,
    compactness_of_mask, grasp_pose, look, part_top_height, px_per_mm_at_plane, search_poses,
};
use vgr::kinematics::{PinholeCamera, SideCamera, WorldPose};
use vgr::scenarios::{Scenario, sim_devices};
use vgr::servo::Strategy as ServoStrategy;
use vgr::sim::{PartPose, SimCell, SimConfig};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e4..1e4f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn classify_is_total_and_monotone(a in any_f64(), b in any_f64(), t in 0.5..3.0f64) {
        let c = ClassifierConfig { max_compactness: t };
        let (da, db) = (classify(a, &c), classify(b, &c));
        if a.is_finite() && b.is_finite() && a <= b && db == Grade::Accept {
            prop_assert_eq!(da, Grade::Accept);
        }
        if !a.is_finite() {
            prop_assert_eq!(da, Grade::Reject);
        }
    }

    #[test]
    fn grasp_poses_land_where_the_camera_looks(
        x in -150.0..150.0f64, y in -150.0..150.0f64, z in 80.0..250.0f64, theta in -3.0..3.0f64,
        u1 in 0.0..640.0f64, v1 in 0.0..480.0f64, u2 in 0.0..640.0f64, v2 in 0.0..480.0f64,
        plane in 0.0..60.0f64, jaw in -1.0..1.0f64,
    ) {
        let camera = PinholeCamera::default();
        let tool = WorldPose::new(x, y, z, theta);
        let centre = ((u1 + u2) / 2.0, (v1 + v2) / 2.0);
        match grasp_pose(&camera, &tool, [(u1, v1), (u2, v2)], centre, plane, jaw, 10.0) {
            Ok(g) => {
                prop_assert!(g.width_mm > 0.0 && g.width_mm.is_finite());
                prop_assert!((g.pose.theta - tool.theta).abs() <= std::f64::consts::FRAC_PI_2 + 1e-9);
                // The jaws close along the grasp axis.
                let jaw_world = g.pose.theta + jaw;
                let d = (jaw_world - g.axis_angle).rem_euclid(std::f64::consts::PI);
                prop_assert!(d.min(std::f64::consts::PI - d) < 1e-9);
                // The grasp centre projects back onto the centre pixel.
                let c = Point3::new(g.center[0], g.center[1], plane);
                let (u, v) = camera.project(&tool, &c).expect("in front of the camera");
                prop_assert!((u - centre.0).abs() < 1e-6 && (v - centre.1).abs() < 1e-6);
            }
            Err(_) => prop_assert!((u1 - u2).abs() < 1e-6 && (v1 - v2).abs() < 1e-6),
        }
    }

    #[test]
    fn geometry_helpers_never_panic(
        x in any_f64(), z in any_f64(), theta in any_f64(), plane in any_f64(), w in any_f64(),
    ) {
        let camera = PinholeCamera::default();
        let tool = WorldPose::new(x, 0.0, z, theta);
        if let Ok(s) = px_per_mm_at_plane(&camera, &tool, plane) {
            prop_assert!(s.is_finite() && s > 0.0);
        }
        if let Ok(h) = part_top_height(&SideCamera::default(), &camera, &tool, w) {
            prop_assert!(h.is_finite() || !z.is_finite());
        }
        let p = (x, z);
        let _ = grasp_pose(&camera, &tool, [p, (w, plane)], p, plane, theta, z);
    }

    #[test]
    fn a_larger_gap_means_a_lower_part(w1 in 0.0..400.0f64, w2 in 0.0..400.0f64, x in -150.0..150.0f64) {
        let tool = WorldPose::new(x, 0.0, 200.0, 0.0);
        let (side, eye) = (SideCamera::default(), PinholeCamera::default());
        let h1 = part_top_height(&side, &eye, &tool, w1).expect("finite");
        let h2 = part_top_height(&side, &eye, &tool, w2).expect("finite");
        prop_assert_eq!(w1 < w2, h1 > h2);
    }

    #[test]
    fn search_poses_stay_inside_and_are_bounded(
        hx in -200.0..200.0f64, hy in -220.0..220.0f64, step in any_f64(), rings in 0u32..5,
    ) {
        let envelope = CellConfig::default_envelope();
        let home = WorldPose::new(hx, hy, 200.0, 0.0);
        let poses = search_poses(&home, &SearchConfig { step_mm: step, rings }, &envelope);
        let r = rings as usize;
        prop_assert!(poses.len() <= 4 * r * (r + 1));
        prop_assert!(poses.iter().all(|p| envelope.contains(p)));
    }

    #[test]
    fn frames_are_picked_in_order_within_range(n in 0usize..500, count in 0usize..12) {
        let p = pick_frames(n, count);
        prop_assert_eq!(p.len(), n.min(count));
        prop_assert!(p.windows(2).all(|w| w[0] < w[1]));
        prop_assert!(p.iter().all(|&i| i < n));
        if n > 0 && count > 1 {
            prop_assert_eq!((p[0], *p.last().expect("non-empty")), (0, n - 1));
        }
    }

    #[test]
    fn toml_text_never_panics(text in "\\PC{0,200}") {
        let _ = CellConfig::from_toml_str(&text);
    }

    #[test]
    fn vision_entry_points_never_panic(
        w in 0u32..48, h in 0u32..48, seed in any::<u64>(), bright in any::<u8>(),
    ) {
        let mut s = seed;
        let img = GrayImage::from_fn(w, h, |_, _| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            Luma([if (s >> 60) > 9 { bright } else { 20 }])
        });
        let _ = look(&img, &CellConfig::default().vision);
        if let Some(c) = compactness_of_mask(&img) {
            prop_assert!(c.is_finite() && c > 0.0);
        }
    }

    #[test]
    fn sequences_compose_from_anything(
        frames in 0usize..9, samples in proptest::collection::vec((any_f64(), any_f64(), any_f64(), any_f64()), 0..40),
        shrink in 0u32..6,
    ) {
        let frame = GrayImage::from_pixel(64, 48, Luma([90]));
        let servo = vec![frame.clone(); frames];
        let pairs: Vec<_> = samples.iter().map(|&(a, b, c, d)| ((a, b), (c, d))).collect();
        let out = compose_sequence(
            &SequenceInput {
                title: "PROP".into(),
                servo_frames: &servo,
                grasp_frame: Some(&frame),
                samples: &pairs,
                chosen: pairs.first().copied(),
                jaw_opening_px: Some(30.0),
                grade: Some(Grade::Reject),
                outcome: "X".into(),
                ..SequenceInput::default()
            },
            shrink,
        );
        let s = shrink.max(1);
        prop_assert_eq!(out.width(), 3 * (64 / s) + 16);
    }
}

proptest! {
    // Whole cycles are expensive: a few cases.
    #![proptest_config(ProptestConfig::with_cases(6))]

    #[test]
    fn every_cycle_ends_safe(
        part in 0usize..6, x in -120.0..160.0f64, y in -60.0..60.0f64, theta in -3.1..3.1f64,
        seed in 0u64..1000,
    ) {
        let sim = SimCell::new(SimConfig::default(), seed).expect("default sim");
        let scenario = Scenario::new("prop", vgr::scenarios::SORTING_PARTS[part], PartPose::new(x, y, theta));
        prop_assume!(scenario.present(&sim).is_ok());
        let mut config = CellConfig::default();
        config.positioning.strategy = ServoStrategy::VisualServo;
        let mut cell = SortingCell::new(config.clone(), sim_devices(&sim), Calibration::default())
            .expect("valid config");
        let record = cell.sort_one();
        prop_assert!(record.safe.is_safe(), "{:?}: {:?}", record.outcome, record.safe);
        prop_assert!(sim.held_part().is_none());
        prop_assert!(config.envelope.contains(&sim.encoder_pose()));
    }
}
