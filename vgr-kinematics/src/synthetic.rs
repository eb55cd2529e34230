//! The image state an ideal point target produces: the projection the
//! calibrations and the servo are tested against without rendering images.

use nalgebra::{Point3, Vector3};

use crate::camera::PinholeCamera;
use crate::error::{KinematicsError, ensure_finite};
use crate::side_camera::SideCamera;
use vgr_types::{ImageState, WorldPose};

/// The [`ImageState`] of a point target whose top centre is at `target`
/// (world, mm) with a marked direction at world angle `target_angle` (rad,
/// counter-clockwise from `+x` seen from above), seen with the tool at
/// `tool`.
///
/// `(u, v)` is the eye-in-hand projection of `target`; `w` is the side-camera
/// row of `target` minus the row of the tool point (the fingertips' lowest
/// point), so it is positive while the gripper is above the part top;
/// `theta` is the image angle of the marked direction, counter-clockwise as
/// displayed (`atan2(−Δv, Δu)`), in `(−π, π]`.
///
/// ```
/// use nalgebra::Point3;
/// use vgr_kinematics::{PinholeCamera, SideCamera, WorldPose, point_image_state};
/// let (camera, side) = (PinholeCamera::default(), SideCamera::default());
/// let tool = WorldPose::new(-40.0, 0.0, 100.0, 0.0); // camera right above the origin
/// let s = point_image_state(&camera, &side, &Point3::new(0.0, 0.0, 20.0), 0.3, &tool)?;
/// assert!((s.u - camera.cx).abs() < 1e-9 && (s.theta - 0.3).abs() < 1e-9);
/// assert!(s.w > 0.0);
/// # Ok::<(), vgr_kinematics::KinematicsError>(())
/// ```
pub fn point_image_state(
    camera: &PinholeCamera,
    side: &SideCamera,
    target: &Point3<f64>,
    target_angle: f64,
    tool: &WorldPose,
) -> Result<ImageState, KinematicsError> {
    ensure_finite("target_angle", target_angle)?;
    let (u, v) = camera.project(tool, target)?;
    // A 1 mm marker: short enough to stay in front of the camera, long
    // enough for the angle to be exact to rounding.
    let marker = target + Vector3::new(target_angle.cos(), target_angle.sin(), 0.0);
    let (mu, mv) = camera.project(tool, &marker)?;
    let theta = (-(mv - v)).atan2(mu - u);
    let (_, part_row) = side.project(target)?;
    let (_, tool_row) = side.project(&Point3::new(tool.x, tool.y, tool.z))?;
    Ok(ImageState::new(u, v, part_row - tool_row, theta))
}
