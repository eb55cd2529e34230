//! Issue 14, D10 and D11: a public function returns finite values or a
//! typed error. Each case here returned `Ok` with NaN or infinity (or, for
//! D10, an angle outside its documented range) on the main of 2026-12-14.

use std::f64::consts::FRAC_PI_2;

use vgr::cell::{part_top_height, px_per_mm_at_plane};
use vgr::kinematics::{ImageState, PinholeCamera, ServoGeometry, SideCamera, WorldPose};
use vgr::nalgebra::{Matrix4, Point3};
use vgr::servo::{ConstantJacobian, FeatureError};

fn tool() -> WorldPose {
    WorldPose::new(0.0, 0.0, 200.0, 0.0)
}

/// D10: θ = −1.5707963267948968 against 0 folded to +π/2, outside
/// [−π/2, π/2).
#[test]
fn the_theta_error_stays_in_its_half_open_range() {
    let measured = ImageState::new(0.0, 0.0, 0.0, -1.570_796_326_794_896_8);
    let error = FeatureError::between(&measured, &ImageState::new(0.0, 0.0, 0.0, 0.0));
    assert!(
        (-FRAC_PI_2..FRAC_PI_2).contains(&error.theta),
        "{}",
        error.theta
    );
    // Any angle folds into the range.
    for k in -2000..=2000 {
        let theta = f64::from(k) * 0.001_234_567 * 1000.0;
        let e = FeatureError::between(
            &ImageState::new(0.0, 0.0, 0.0, theta),
            &ImageState::new(0.0, 0.0, 0.0, 0.0),
        );
        assert!(
            (-FRAC_PI_2..FRAC_PI_2).contains(&e.theta),
            "{theta} → {}",
            e.theta
        );
    }
}

/// A pinhole camera with zero focal length back-projected to `[NaN; 3]`.
#[test]
fn a_zero_focal_length_is_an_error_when_back_projecting() {
    let camera = PinholeCamera {
        focal_px: 0.0,
        ..PinholeCamera::default()
    };
    let result = camera.backproject_to_plane(&tool(), 100.0, 100.0, 0.0);
    assert!(result.is_err(), "{result:?}");
}

/// A side camera with a NaN focal length projected to `(NaN, NaN)`, and its
/// `validate` (new) refuses it.
#[test]
fn a_nan_side_camera_is_an_error_and_fails_validation() {
    let side = SideCamera {
        focal_px: f64::NAN,
        ..SideCamera::default()
    };
    assert!(side.project(&Point3::new(0.0, 0.0, 100.0)).is_err());
    assert!(side.px_per_mm_at_depth(600.0).is_err());
    assert!(side.validate().is_err());
    assert!(SideCamera::default().validate().is_ok());
}

/// `target_depth(1e308)` was `Ok(inf)` (with a side-camera scale below
/// 1 px/mm: here 0.5 px/mm, the part 1.8 m from the side camera).
#[test]
fn a_huge_side_gap_is_an_error_not_an_infinite_depth() {
    let geometry =
        ServoGeometry::from_cameras(&PinholeCamera::default(), &SideCamera::default(), 1800.0)
            .expect("default cameras");
    assert!(geometry.target_depth(1e308).is_err());
    assert!(geometry.target_depth(155.0).is_ok_and(f64::is_finite));
}

/// `part_top_height` with the tool at z = ∞ was `Ok(inf)`.
#[test]
fn an_infinite_tool_height_is_an_error() {
    let tool = WorldPose::new(0.0, 0.0, f64::INFINITY, 0.0);
    let result = part_top_height(
        &SideCamera::default(),
        &PinholeCamera::default(),
        &tool,
        150.0,
    );
    assert!(result.is_err(), "{result:?}");
}

/// `px_per_mm_at_plane` returned 0 for a 5e-324 px focal length, which
/// passes validation (positive and finite).
#[test]
fn a_scale_that_rounds_to_zero_is_an_error() {
    let camera = PinholeCamera {
        focal_px: 5e-324,
        ..PinholeCamera::default()
    };
    assert!(camera.validate().is_ok());
    let result = px_per_mm_at_plane(&camera, &tool(), 0.0);
    assert!(result.is_err(), "{result:?}");
    let scale =
        px_per_mm_at_plane(&PinholeCamera::default(), &tool(), 0.0).expect("default camera");
    assert!(scale.is_finite() && scale > 0.0);
}

/// `ConstantJacobian::from_interaction(5.7e-78·I)` had an infinite inverse
/// (the determinant underflowed); it is the exact 1/5.7e-78·I.
#[test]
fn a_tiny_but_regular_interaction_matrix_has_its_finite_inverse() {
    let j = Matrix4::identity() * 5.7e-78;
    let model = ConstantJacobian::from_interaction(&j).expect("regular");
    let inverse = model.inverse();
    assert!(inverse.iter().all(|x| x.is_finite()));
    assert!(
        (inverse[(0, 0)] * 5.7e-78 - 1.0).abs() < 1e-12,
        "{}",
        inverse[(0, 0)]
    );
    assert_eq!(inverse[(0, 1)], 0.0);
}

/// `polygon_angle_from_moments` with a blob centroid of (1e300, 1.5) (the
/// fields are public) was `Ok(NaN)`.
#[test]
fn a_far_off_centroid_gives_a_finite_angle_or_an_error() {
    let image = vgr::image::GrayImage::from_fn(60, 60, |x, y| {
        // Rows on both sides of the centroid's y = 1.5, so the angles of the
        // far-off pixels flip between +π and −π.
        let inside = x < 40 && y < 40;
        vgr::image::Luma([if inside { 255 } else { 0 }])
    });
    let mut labelling = vgr::vision::label_blobs(&image);
    labelling.blobs[0].centroid = (1e300, 1.5);
    match vgr::vision::polygon_angle_from_moments(&labelling, 1, 4) {
        Ok(angle) => assert!(angle.is_finite(), "{angle}"),
        Err(e) => assert!(
            matches!(e, vgr::vision::VisionError::NoOrientation { .. }),
            "{e}"
        ),
    }
}
