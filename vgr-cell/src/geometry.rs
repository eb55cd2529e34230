//! From image to arm: millimetres to pixels at the current height, and an
//! image grasp (two contact pixels) to the tool pose that executes it.
//!
//! Frames are vgr-kinematics': the eye camera is mounted `mount.offset` from
//! the tool point in the tool frame, so the camera-to-gripper offset is
//! applied by back-projecting the grasp pixels through the camera model onto
//! the plane of the part's top face. That also turns the image grasp axis into
//! a world direction, whatever the camera's yaw on the tool.

use nalgebra::Point3;
use vgr_kinematics::{PinholeCamera, SideCamera, WorldPose};

use crate::error::Error;

/// A pixel position `(u, v)`.
pub type Pixel = (f64, f64);

/// Pixels per millimetre on the horizontal plane `z = plane_z`, seen by the
/// eye camera with the tool at `tool` (measured along the optical axis, so a
/// small mount tilt is accounted for).
pub fn px_per_mm_at_plane(
    camera: &PinholeCamera,
    tool: &WorldPose,
    plane_z: f64,
) -> Result<f64, Error> {
    camera.validate()?;
    let on_axis = camera.backproject_to_plane(tool, camera.cx, camera.cy, plane_z)?;
    let depth = camera.world_to_camera(tool, &on_axis).z;
    if !(depth.is_finite() && depth > 1e-6) {
        return Err(Error::Geometry(format!(
            "the plane z = {plane_z} mm is not in front of the eye camera (depth {depth} mm)"
        )));
    }
    let scale = camera.focal_px / depth;
    // A focal length that validates (tiny, but positive) can still give a
    // scale that rounds to 0, which every later division would turn into ∞.
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::Geometry(format!(
            "the eye camera's scale on z = {plane_z} mm is {scale} px/mm"
        )));
    }
    Ok(scale)
}

/// Height of the part's top face above the table, from the side camera's
/// `w` (the pixel gap between the tool point and the part top).
///
/// The gap is scaled at the depth of the eye camera's optical centre along
/// the side camera's axis (world x): after positioning the part lies under
/// the eye camera, so that is where the side camera sees it.
pub fn part_top_height(
    side: &SideCamera,
    eye: &PinholeCamera,
    tool: &WorldPose,
    w_px: f64,
) -> Result<f64, Error> {
    if !w_px.is_finite() {
        return Err(Error::Geometry(format!("w = {w_px} px is not finite")));
    }
    if !tool.is_finite() {
        return Err(Error::Geometry(format!(
            "the tool pose {tool:?} is not finite"
        )));
    }
    let depth = eye.position_in_world(tool).x - side.position[0];
    let scale = side.px_per_mm_at_depth(depth)?;
    let height = tool.z - w_px / scale;
    if !height.is_finite() {
        return Err(Error::Geometry(format!(
            "the part top height overflows ({height} mm from w = {w_px} px)"
        )));
    }
    Ok(height)
}

/// Where and how the arm executes an image grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GraspPose {
    /// The grasp centre on the part's top face, world mm.
    pub center: [f64; 3],
    /// Direction of the grasp axis (contact 1 → contact 2) in the world, rad.
    pub axis_angle: f64,
    /// Distance between the two contacts on the top face, mm.
    pub width_mm: f64,
    /// The tool pose that closes the jaws on the contacts: tool point at the
    /// grasp centre, at the grasp height, turned so the jaws close along the
    /// grasp axis.
    pub pose: WorldPose,
    /// The jaw opening to come down with, mm: `None` opens the jaws fully,
    /// a width pre-shapes them to it ([`vgr_hal::Gripper::open_to`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub opening_mm: Option<f64>,
}

impl GraspPose {
    /// The tool pose straight above the grasp at height `z` (mm), turned
    /// for it: where the arm goes before it comes down to close.
    pub fn approach(&self, z: f64) -> WorldPose {
        WorldPose::new(self.pose.x, self.pose.y, z, self.pose.theta)
    }
}

/// Converts an image grasp to an arm pose (with the jaws fully open: set
/// [`GraspPose::opening_mm`] to pre-shape them).
///
/// * `tool` is the pose at which the image was taken, `camera` the eye camera
///   model, `plane_z` the height of the part's top face (mm).
/// * `jaw_axis` is the direction the jaws close along, in the tool frame (rad
///   from tool `+x`). A parallel-jaw gripper is symmetric under a half turn,
///   so of the two tool angles that align the jaws with the grasp axis the
///   one nearest `tool.theta` is chosen.
/// * `grasp_z` is the tool-point height at which the jaws close.
pub fn grasp_pose(
    camera: &PinholeCamera,
    tool: &WorldPose,
    contacts: [Pixel; 2],
    center: Pixel,
    plane_z: f64,
    jaw_axis: f64,
    grasp_z: f64,
) -> Result<GraspPose, Error> {
    camera.validate()?;
    if !(jaw_axis.is_finite() && grasp_z.is_finite()) {
        return Err(Error::Geometry(format!(
            "jaw axis {jaw_axis} rad and grasp height {grasp_z} mm must be finite"
        )));
    }
    let onto_top = |(u, v): Pixel| -> Result<Point3<f64>, Error> {
        Ok(camera.backproject_to_plane(tool, u, v, plane_z)?)
    };
    let p1 = onto_top(contacts[0])?;
    let p2 = onto_top(contacts[1])?;
    let c = onto_top(center)?;
    let axis = p2 - p1;
    let width_mm = axis.xy().norm();
    if width_mm < 1e-9 {
        return Err(Error::Geometry(
            "the two grasp contacts coincide on the top face".into(),
        ));
    }
    let axis_angle = axis.y.atan2(axis.x);
    let theta = nearest_equivalent(axis_angle - jaw_axis, tool.theta, std::f64::consts::PI);
    Ok(GraspPose {
        center: [c.x, c.y, c.z],
        axis_angle,
        width_mm,
        pose: WorldPose::new(c.x, c.y, grasp_z, theta),
        opening_mm: None,
    })
}

/// The value `angle + k·period` (integer `k`) nearest `reference`.
pub fn nearest_equivalent(angle: f64, reference: f64, period: f64) -> f64 {
    angle + ((reference - angle) / period).round() * period
}

/// The tool pose, at height `z` and heading `theta`, that puts the optical
/// centre of `camera` (mounted on the tool) straight above `at` (world mm).
pub(crate) fn camera_over(camera: &PinholeCamera, at: [f64; 2], z: f64, theta: f64) -> WorldPose {
    let (sin, cos) = theta.sin_cos();
    let [ox, oy, _] = camera.mount.offset;
    WorldPose::new(
        at[0] - (cos * ox - sin * oy),
        at[1] - (sin * ox + cos * oy),
        z,
        theta,
    )
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use approx::assert_abs_diff_eq;

    use super::*;

    fn camera() -> PinholeCamera {
        PinholeCamera::default()
    }

    #[test]
    fn scale_at_a_plane_is_focal_over_depth() {
        let cam = camera();
        let tool = WorldPose::new(0.0, 0.0, 100.0, 0.3);
        // Optical centre at z = 100 + 120 = 220 mm; a plane at 20 mm is 200 mm away.
        let s = px_per_mm_at_plane(&cam, &tool, 20.0).expect("plane in front");
        assert_abs_diff_eq!(s, 800.0 / 200.0, epsilon = 1e-9);
        assert!(px_per_mm_at_plane(&cam, &tool, 500.0).is_err());
    }

    #[test]
    fn a_part_centred_in_the_image_is_grasped_one_mount_offset_away() {
        // At θ = 0 the camera sits 40 mm along tool +x: a part centred in the
        // image lies 40 mm along world +x from the tool point.
        let cam = camera();
        let tool = WorldPose::new(10.0, 20.0, 150.0, 0.0);
        let depth = tool.z + 120.0 - 30.0;
        let half = 25.0 * 800.0 / depth; // a 50 mm wide grasp, in px
        let g = grasp_pose(
            &cam,
            &tool,
            [(cam.cx - half, cam.cy), (cam.cx + half, cam.cy)],
            (cam.cx, cam.cy),
            30.0,
            0.0,
            15.0,
        )
        .expect("valid grasp");
        assert_abs_diff_eq!(g.pose.x, 50.0, epsilon = 1e-9);
        assert_abs_diff_eq!(g.pose.y, 20.0, epsilon = 1e-9);
        assert_abs_diff_eq!(g.pose.z, 15.0, epsilon = 1e-12);
        assert_abs_diff_eq!(g.width_mm, 50.0, epsilon = 1e-9);
        // Image u runs along world +x at θ = 0: the jaws need no turn.
        assert_abs_diff_eq!(g.pose.theta, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn the_offset_turns_with_the_tool() {
        // At θ = π/2 the mount offset (40, 0) points along world +y and image
        // u runs along world +y, v along world +x.
        let cam = camera();
        let tool = WorldPose::new(0.0, 0.0, 150.0, FRAC_PI_2);
        let g = grasp_pose(
            &cam,
            &tool,
            [(cam.cx, cam.cy - 40.0), (cam.cx, cam.cy + 40.0)],
            (cam.cx, cam.cy),
            0.0,
            0.0,
            5.0,
        )
        .expect("valid grasp");
        assert_abs_diff_eq!(g.pose.x, 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(g.pose.y, 40.0, epsilon = 1e-9);
        // Down the image is world +x at θ = π/2, so the grasp axis points
        // along world +x and the jaws (closing along tool x) must too: θ = 0
        // or π, both a quarter turn away.
        assert_abs_diff_eq!(g.axis_angle, 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(g.pose.theta.sin(), 0.0, epsilon = 1e-9);
    }

    #[test]
    fn a_diagonal_image_grasp_becomes_the_mirrored_world_angle() {
        // v runs along world −y at θ = 0, so an image axis at +30° (u right,
        // v down) is a world axis at −30°.
        let cam = camera();
        let tool = WorldPose::new(0.0, 0.0, 150.0, 0.0);
        let a = 30f64.to_radians();
        let (du, dv) = (60.0 * a.cos(), 60.0 * a.sin());
        let g = grasp_pose(
            &cam,
            &tool,
            [(cam.cx - du, cam.cy - dv), (cam.cx + du, cam.cy + dv)],
            (cam.cx, cam.cy),
            0.0,
            0.0,
            5.0,
        )
        .expect("valid grasp");
        assert_abs_diff_eq!(g.axis_angle, -a, epsilon = 1e-9);
        assert_abs_diff_eq!(g.pose.theta, -a, epsilon = 1e-9);
        // Jaws closing along tool y need a quarter turn less.
        let g = grasp_pose(
            &cam,
            &tool,
            [(cam.cx - du, cam.cy - dv), (cam.cx + du, cam.cy + dv)],
            (cam.cx, cam.cy),
            0.0,
            FRAC_PI_2,
            5.0,
        )
        .expect("valid grasp");
        assert_abs_diff_eq!(g.pose.theta, -a - FRAC_PI_2 + PI, epsilon = 1e-9);
    }

    #[test]
    fn grasping_what_the_camera_sees_hits_the_projected_world_points() {
        // Independent check with a rotated, tilted mount: project two known
        // world points, convert the pixels back, and compare.
        let mut cam = camera();
        cam.mount.yaw = 0.05;
        cam.mount.pitch = 0.01;
        cam.mount.offset = [35.0, -8.0, 110.0];
        let tool = WorldPose::new(-12.0, 40.0, 160.0, 0.7);
        let a = Point3::new(5.0, 60.0, 25.0);
        let b = Point3::new(45.0, 90.0, 25.0);
        let pa = cam.project(&tool, &a).expect("in view");
        let pb = cam.project(&tool, &b).expect("in view");
        let mid = Point3::from((a.coords + b.coords) / 2.0);
        let pm = cam.project(&tool, &mid).expect("in view");
        let g = grasp_pose(&cam, &tool, [pa, pb], pm, 25.0, 0.0, 10.0).expect("valid");
        assert_abs_diff_eq!(g.pose.x, 25.0, epsilon = 1e-6);
        assert_abs_diff_eq!(g.pose.y, 75.0, epsilon = 1e-6);
        assert_abs_diff_eq!(g.width_mm, 50.0, epsilon = 1e-6);
        assert_abs_diff_eq!(g.axis_angle, (30.0f64).atan2(40.0), epsilon = 1e-9);
        // The chosen θ lies within a quarter turn of the current one.
        assert!((g.pose.theta - tool.theta).abs() <= FRAC_PI_2 + 1e-12);
    }

    #[test]
    fn side_camera_gap_gives_the_part_height() {
        let side = SideCamera::default();
        let eye = camera();
        // Tool at x = −40 puts the eye camera at x = 0: 600 mm from the side
        // camera, 1.5 px/mm.
        let tool = WorldPose::new(-40.0, 0.0, 180.0, 0.0);
        let z = part_top_height(&side, &eye, &tool, 150.0).expect("finite");
        assert_abs_diff_eq!(z, 80.0, epsilon = 1e-9);
        assert!(part_top_height(&side, &eye, &tool, f64::NAN).is_err());
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let cam = camera();
        let tool = WorldPose::new(0.0, 0.0, 150.0, 0.0);
        let p = (cam.cx, cam.cy);
        assert!(grasp_pose(&cam, &tool, [p, p], p, 0.0, 0.0, 5.0).is_err());
        assert!(grasp_pose(&cam, &tool, [p, (1.0, 1.0)], p, f64::NAN, 0.0, 5.0).is_err());
        assert!(grasp_pose(&cam, &tool, [p, (1.0, 1.0)], p, 0.0, f64::INFINITY, 5.0).is_err());
        let nan_tool = WorldPose::new(f64::NAN, 0.0, 150.0, 0.0);
        assert!(grasp_pose(&cam, &nan_tool, [p, (1.0, 1.0)], p, 0.0, 0.0, 5.0).is_err());
    }

    #[test]
    fn nearest_equivalent_folds_by_the_period() {
        assert_abs_diff_eq!(nearest_equivalent(3.0, 0.0, PI), 3.0 - PI, epsilon = 1e-12);
        assert_abs_diff_eq!(
            nearest_equivalent(-1.0, 2.0, PI),
            -1.0 + PI,
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(nearest_equivalent(0.2, 0.0, PI), 0.2, epsilon = 1e-12);
    }

    #[test]
    fn the_camera_over_a_point_puts_its_optical_centre_above_it() {
        let camera = crate::CellConfig::default().eye_camera;
        for theta in [0.0, 0.7, -2.0] {
            let pose = camera_over(&camera, [30.0, -40.0], 250.0, theta);
            let c = camera.position_in_world(&pose);
            assert!(
                (c.x - 30.0).abs() < 1e-9 && (c.y + 40.0).abs() < 1e-9,
                "{c:?}"
            );
        }
    }
}
