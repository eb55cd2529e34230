//! Extreme but representable values: a typed error or a finite answer,
//! never a panic.

use proptest::prelude::*;
use vgr_kinematics::{
    CameraMount, ImageState, PinholeCamera, SampleBox, ServoGeometry, SideCamera, TwoBoxWorkspace,
    WorldPose, interaction_matrix, inverse_jacobian,
};

fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -500.0..500.0f64,
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(5e-324),
        1 => Just(1e300),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

#[test]
fn a_plan_with_enormous_boxes_gives_finite_poses_or_an_error() {
    for (size, center) in [
        (f64::MAX, 0.0),
        (1e308, 0.0),
        (1.5e308, f64::MAX),
        (10.0, f64::MAX),
    ] {
        let b = SampleBox {
            size: [size, 10.0, 10.0],
            center: [center, 0.0, 50.0],
            count: 4,
        };
        let plan = TwoBoxWorkspace {
            upper: b,
            lower: b,
            seed: 1,
        };
        if let Ok(poses) = plan.sample(&WorldPose::default()) {
            assert!(poses.iter().all(WorldPose::is_finite), "{size}: {poses:?}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn plan_sampling_with_extreme_boxes_never_panics(
        size in proptest::array::uniform3(extreme()),
        center in proptest::array::uniform3(extreme()),
        base in proptest::array::uniform4(extreme()),
        count in 0usize..4,
    ) {
        let b = SampleBox { size, center, count };
        let plan = TwoBoxWorkspace { upper: b, lower: b, seed: 3 };
        let base = WorldPose::new(base[0], base[1], base[2], base[3]);
        if let Ok(poses) = plan.sample(&base) {
            prop_assert!(poses.iter().all(WorldPose::is_finite));
        }
    }

    #[test]
    fn jacobians_with_extreme_geometry_never_panic(
        g in proptest::array::uniform9(extreme()),
        s in proptest::array::uniform4(extreme()),
    ) {
        let geometry = ServoGeometry {
            focal_px: g[0],
            cx: g[1],
            cy: g[2],
            mount_offset: [g[3], g[4], g[5]],
            mount_yaw: g[6],
            side_px_per_mm: g[7],
            tool_theta: g[8],
        };
        let state = ImageState::new(s[0], s[1], s[2], s[3]);
        if let Ok(j) = interaction_matrix(&state, &geometry) {
            prop_assert!(j.iter().all(|x| x.is_finite()));
        }
        if let Ok(j) = inverse_jacobian(&state, &geometry) {
            prop_assert!(j.iter().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn cameras_with_extreme_values_never_panic(
        c in proptest::array::uniform9(extreme()),
        p in proptest::array::uniform4(extreme()),
        q in proptest::array::uniform3(extreme()),
    ) {
        let camera = PinholeCamera {
            focal_px: c[0],
            cx: c[1],
            cy: c[2],
            mount: CameraMount {
                offset: [c[3], c[4], c[5]],
                yaw: c[6],
                pitch: c[7],
                roll: c[8],
            },
            ..PinholeCamera::default()
        };
        let tool = WorldPose::new(p[0], p[1], p[2], p[3]);
        let point = nalgebra::Point3::new(q[0], q[1], q[2]);
        let _ = camera.validate();
        if let Ok((u, v)) = camera.project(&tool, &point) {
            prop_assert!(u.is_finite() && v.is_finite());
        }
        let _ = camera.backproject_to_plane(&tool, q[0], q[1], q[2]);
        let _ = camera.contains(q[0], q[1]);
        let side = SideCamera {
            focal_px: c[0],
            ..SideCamera::default()
        };
        let _ = side.project(&point);
        let _ = side.px_per_mm_at_depth(q[2]);
        let _ = ServoGeometry::from_cameras(&camera, &side, q[1]);
    }
}

/// The angle helpers agree with the projection: a marked direction at world
/// angle α, measured in pixels the way vision measures (from +u toward +v),
/// converts to the `theta` that `point_image_state` reports.
#[test]
fn pixel_angles_convert_to_the_image_state_theta() {
    use vgr_kinematics::point_image_state;
    let (camera, side) = (PinholeCamera::default(), SideCamera::default());
    let target = nalgebra::Point3::new(0.0, 0.0, 20.0);
    for heading in [0.0, 0.4, -1.1] {
        let tool = WorldPose::new(-40.0, 0.0, 100.0, heading);
        for i in -7..=7 {
            let alpha = f64::from(i) * 0.2;
            let s = point_image_state(&camera, &side, &target, alpha, &tool).expect("in view");
            let (u, v) = camera.project(&tool, &target).expect("in view");
            let tip = target + nalgebra::Vector3::new(alpha.cos(), alpha.sin(), 0.0);
            let (mu, mv) = camera.project(&tool, &tip).expect("in view");
            let pixel_angle = (mv - v).atan2(mu - u);
            let theta = ImageState::theta_from_pixel_angle(pixel_angle);
            let diff = (theta - s.theta).rem_euclid(std::f64::consts::TAU);
            assert!(
                diff.min(std::f64::consts::TAU - diff) < 1e-9,
                "α {alpha}: {theta} vs {}",
                s.theta
            );
            assert_eq!(ImageState::pixel_angle_from_theta(theta), pixel_angle);
        }
    }
}
