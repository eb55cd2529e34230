//! The fixed external (side) camera: it looks along world `+x` and measures
//! heights, giving the `w` feature (thesis §2, Fig. 1).

use nalgebra::Point3;

use crate::error::{KinematicsError, ensure_finite};

/// A fixed pinhole camera looking along world `+x` with world `z` up in its
/// image: image `u` grows towards world `−y`, image `v` towards world `−z`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SideCamera {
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
    /// Optical centre in world coordinates, mm.
    pub position: [f64; 3],
}

impl Default for SideCamera {
    /// 640×480, focal length 900 px, 600 mm in front of the work area
    /// (at `x = −600`), 120 mm above the table.
    fn default() -> Self {
        Self {
            focal_px: 900.0,
            cx: 319.5,
            cy: 239.5,
            width: 640,
            height: 480,
            position: [-600.0, 0.0, 120.0],
        }
    }
}

impl SideCamera {
    /// Checks that every parameter is finite and the focal length and image
    /// size are positive.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        for (name, value) in [
            ("focal_px", self.focal_px),
            ("cx", self.cx),
            ("cy", self.cy),
            ("position.x", self.position[0]),
            ("position.y", self.position[1]),
            ("position.z", self.position[2]),
        ] {
            ensure_finite(name, value)?;
        }
        crate::camera::check_intrinsics(self.focal_px, self.width, self.height)
    }

    /// Projects a world point (mm) to `(u, v)`, px.
    pub fn project(&self, point: &Point3<f64>) -> Result<(f64, f64), KinematicsError> {
        for (name, value) in [
            ("point.x", point.x),
            ("point.y", point.y),
            ("point.z", point.z),
        ] {
            ensure_finite(name, value)?;
        }
        let depth = point.x - self.position[0];
        if depth <= 1e-9 {
            return Err(KinematicsError::BehindCamera { depth });
        }
        let u = self.cx - self.focal_px * (point.y - self.position[1]) / depth;
        let v = self.cy - self.focal_px * (point.z - self.position[2]) / depth;
        // The fields are public and unchecked here (see `validate`): a NaN
        // focal length or an overflow gives an error, not NaN pixels.
        ensure_finite("u", u)?;
        ensure_finite("v", v)?;
        Ok((u, v))
    }

    /// Pixels of image height per millimetre of world height at depth
    /// `depth` mm along the optical axis.
    pub fn px_per_mm_at_depth(&self, depth: f64) -> Result<f64, KinematicsError> {
        ensure_finite("depth", depth)?;
        if depth <= 1e-9 {
            return Err(KinematicsError::BehindCamera { depth });
        }
        let scale = self.focal_px / depth;
        if !(scale.is_finite() && scale > 0.0) {
            return Err(KinematicsError::InvalidParameter {
                name: "focal_px",
                reason: format!("gives a scale of {scale} px/mm at depth {depth} mm"),
            });
        }
        Ok(scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn higher_points_appear_higher_in_the_image() {
        let camera = SideCamera::default();
        let (_, low) = camera
            .project(&Point3::new(0.0, 0.0, 0.0))
            .expect("in front");
        let (_, high) = camera
            .project(&Point3::new(0.0, 0.0, 50.0))
            .expect("in front");
        let scale = camera.px_per_mm_at_depth(600.0).expect("positive depth");
        assert!((low - high - 50.0 * scale).abs() < 1e-9);
    }

    #[test]
    fn positive_y_appears_to_the_left() {
        let camera = SideCamera::default();
        let (u, _) = camera
            .project(&Point3::new(0.0, 10.0, 120.0))
            .expect("in front");
        assert!(u < camera.cx);
    }
}
