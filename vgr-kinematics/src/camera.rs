//! The pinhole model of the eye-in-hand camera.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::error::{KinematicsError, ensure_finite};
use vgr_types::WorldPose;

/// Where the camera sits on the tool: an offset from the θ axis and a small
/// rotation, both in the tool frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CameraMount {
    /// Optical centre relative to the tool point, tool frame, mm
    /// (`[x, y, z]`; `z` is the camera's height above the fingertips).
    pub offset: [f64; 3],
    /// Misalignment about the optical axis, rad (the θ of §4.1, Fig. 7).
    pub yaw: f64,
    /// Tilt about the tool `y` axis, rad.
    pub pitch: f64,
    /// Tilt about the tool `x` axis, rad.
    pub roll: f64,
}

impl Default for CameraMount {
    /// 40 mm beside the θ axis, 120 mm above the fingertips, no rotation.
    fn default() -> Self {
        Self {
            offset: [40.0, 0.0, 120.0],
            yaw: 0.0,
            pitch: 0.0,
            roll: 0.0,
        }
    }
}

/// A pinhole camera carried by the tool and looking down.
///
/// See the crate docs for the frames. Square pixels; no lens distortion.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PinholeCamera {
    /// Focal length, px.
    pub focal_px: f64,
    /// Principal point `u`, px.
    pub cx: f64,
    /// Principal point `v`, px.
    pub cy: f64,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// How the camera is mounted on the tool.
    pub mount: CameraMount,
}

impl Default for PinholeCamera {
    /// 640×480, focal length 800 px, principal point at the image centre,
    /// the default [`CameraMount`].
    fn default() -> Self {
        Self {
            focal_px: 800.0,
            cx: 319.5,
            cy: 239.5,
            width: 640,
            height: 480,
            mount: CameraMount::default(),
        }
    }
}

/// A positive focal length and a non-empty image: what both camera models
/// require beyond finite values.
pub(crate) fn check_intrinsics(
    focal_px: f64,
    width: u32,
    height: u32,
) -> Result<(), KinematicsError> {
    if focal_px <= 0.0 {
        return Err(KinematicsError::InvalidParameter {
            name: "focal_px",
            reason: format!("must be positive, got {focal_px}"),
        });
    }
    if width == 0 || height == 0 {
        return Err(KinematicsError::InvalidParameter {
            name: "image size",
            reason: format!("must be non-zero, got {width}×{height}"),
        });
    }
    Ok(())
}

impl PinholeCamera {
    /// Checks that every parameter is finite and the focal length and image
    /// size are positive.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        ensure_finite("focal_px", self.focal_px)?;
        ensure_finite("cx", self.cx)?;
        ensure_finite("cy", self.cy)?;
        for (name, value) in [
            ("mount.offset.x", self.mount.offset[0]),
            ("mount.offset.y", self.mount.offset[1]),
            ("mount.offset.z", self.mount.offset[2]),
            ("mount.yaw", self.mount.yaw),
            ("mount.pitch", self.mount.pitch),
            ("mount.roll", self.mount.roll),
        ] {
            ensure_finite(name, value)?;
        }
        check_intrinsics(self.focal_px, self.width, self.height)
    }

    /// Rotation from camera to world coordinates for a tool at `tool`.
    pub fn rotation_to_world(&self, tool: &WorldPose) -> Rotation3<f64> {
        let tool_rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), tool.theta);
        let mount = Rotation3::from_euler_angles(self.mount.roll, self.mount.pitch, self.mount.yaw);
        // Looking down: camera x = tool x, camera y = tool −y, camera z = tool −z.
        let down = Rotation3::from_matrix_unchecked(Matrix3::new(
            1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0, //
            0.0, 0.0, -1.0,
        ));
        tool_rotation * mount * down
    }

    /// The optical centre in world coordinates for a tool at `tool`, mm.
    pub fn position_in_world(&self, tool: &WorldPose) -> Point3<f64> {
        let tool_rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), tool.theta);
        let offset = Vector3::from(self.mount.offset);
        Point3::new(tool.x, tool.y, tool.z) + tool_rotation * offset
    }

    /// A world point in camera coordinates (mm; `z` is depth along the optical axis).
    pub fn world_to_camera(&self, tool: &WorldPose, point: &Point3<f64>) -> Vector3<f64> {
        self.rotation_to_world(tool).inverse() * (point - self.position_in_world(tool))
    }

    /// Projects a world point (mm) to pixel coordinates `(u, v)` for a tool
    /// at `tool`. The pixel may lie outside the image; check with
    /// [`PinholeCamera::contains`].
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use vgr_kinematics::{PinholeCamera, WorldPose};
    /// let camera = PinholeCamera::default();
    /// // The camera straight above a point (tool behind it by the mount offset)
    /// // sees it at the principal point.
    /// let [ox, oy, _] = camera.mount.offset;
    /// let tool = WorldPose::new(-ox, -oy, 100.0, 0.0);
    /// let (u, v) = camera.project(&tool, &Point3::new(0.0, 0.0, 0.0))?;
    /// assert!((u - camera.cx).abs() < 1e-9 && (v - camera.cy).abs() < 1e-9);
    /// // At θ = 0 image u runs along world +x.
    /// let (u2, _) = camera.project(&tool, &Point3::new(5.0, 0.0, 0.0))?;
    /// assert!(u2 > u);
    /// # Ok::<(), vgr_kinematics::KinematicsError>(())
    /// ```
    pub fn project(
        &self,
        tool: &WorldPose,
        point: &Point3<f64>,
    ) -> Result<(f64, f64), KinematicsError> {
        if !tool.is_finite() {
            return Err(KinematicsError::NotFinite {
                name: "tool pose",
                value: f64::NAN,
            });
        }
        for (name, value) in [
            ("point.x", point.x),
            ("point.y", point.y),
            ("point.z", point.z),
        ] {
            ensure_finite(name, value)?;
        }
        let p = self.world_to_camera(tool, point);
        if p.z <= 1e-9 {
            return Err(KinematicsError::BehindCamera { depth: p.z });
        }
        let (u, v) = (
            self.cx + self.focal_px * p.x / p.z,
            self.cy + self.focal_px * p.y / p.z,
        );
        // Finite inputs can still overflow (a point 1e308 mm away, a
        // degenerate camera): say so rather than hand out NaN pixels.
        for (name, value) in [("u", u), ("v", v)] {
            ensure_finite(name, value)?;
        }
        Ok((u, v))
    }

    /// The world point on the horizontal plane `z = plane_z` seen at pixel
    /// `(u, v)` for a tool at `tool`.
    pub fn backproject_to_plane(
        &self,
        tool: &WorldPose,
        u: f64,
        v: f64,
        plane_z: f64,
    ) -> Result<Point3<f64>, KinematicsError> {
        ensure_finite("u", u)?;
        ensure_finite("v", v)?;
        ensure_finite("plane_z", plane_z)?;
        if !tool.is_finite() {
            return Err(KinematicsError::NotFinite {
                name: "tool pose",
                value: f64::NAN,
            });
        }
        let ray_camera = Vector3::new(
            (u - self.cx) / self.focal_px,
            (v - self.cy) / self.focal_px,
            1.0,
        );
        let ray = self.rotation_to_world(tool) * ray_camera;
        let origin = self.position_in_world(tool);
        if ray.z.abs() < 1e-12 {
            return Err(KinematicsError::Singular { determinant: ray.z });
        }
        let t = (plane_z - origin.z) / ray.z;
        if t <= 0.0 {
            return Err(KinematicsError::BehindCamera { depth: t });
        }
        let point = origin + ray * t;
        // A degenerate camera (zero focal length) or extreme inputs give a
        // NaN or infinite ray: an error, not a NaN point.
        for (name, value) in [
            ("point.x", point.x),
            ("point.y", point.y),
            ("point.z", point.z),
        ] {
            ensure_finite(name, value)?;
        }
        Ok(point)
    }

    /// True when `(u, v)` lies inside the image.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u >= -0.5
            && v >= -0.5
            && u < f64::from(self.width) - 0.5
            && v < f64::from(self.height) - 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_below_the_camera_projects_to_the_principal_point() {
        let camera = PinholeCamera::default();
        let tool = WorldPose::new(10.0, -20.0, 200.0, 0.7);
        let below = camera.position_in_world(&tool) - Vector3::new(0.0, 0.0, 250.0);
        let (u, v) = camera.project(&tool, &below).expect("in front");
        assert!((u - camera.cx).abs() < 1e-9 && (v - camera.cy).abs() < 1e-9);
    }

    #[test]
    fn image_axes_follow_world_x_and_minus_y_at_theta_zero() {
        let camera = PinholeCamera::default();
        let tool = WorldPose::new(0.0, 0.0, 200.0, 0.0);
        let c = camera.position_in_world(&tool);
        let depth = c.z;
        let (u, v) = camera
            .project(&tool, &Point3::new(c.x + 10.0, c.y, 0.0))
            .expect("in front");
        assert!((u - camera.cx - camera.focal_px * 10.0 / depth).abs() < 1e-9);
        assert!((v - camera.cy).abs() < 1e-9);
        let (u, v) = camera
            .project(&tool, &Point3::new(c.x, c.y + 10.0, 0.0))
            .expect("in front");
        assert!((u - camera.cx).abs() < 1e-9);
        assert!((v - camera.cy + camera.focal_px * 10.0 / depth).abs() < 1e-9);
    }

    #[test]
    fn backprojection_inverts_projection() {
        let mut camera = PinholeCamera::default();
        camera.mount.yaw = 0.03;
        camera.mount.pitch = -0.01;
        let tool = WorldPose::new(5.0, 7.0, 180.0, -0.4);
        let p = Point3::new(30.0, -12.0, 15.0);
        let (u, v) = camera.project(&tool, &p).expect("in front");
        let q = camera
            .backproject_to_plane(&tool, u, v, 15.0)
            .expect("hits plane");
        assert!((p - q).norm() < 1e-9);
    }
}
