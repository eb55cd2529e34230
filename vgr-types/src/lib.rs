//! The value types every vgr layer shares, with no dependencies (features:
//! `serde` for derives, `nalgebra` for `Vector4<f64>` conversions).
//!
//! Frames and units are those of `vgr-kinematics`: a [`WorldPose`] is the
//! arm's tool point (the centre between the fingertips) in world millimetres,
//! `z` up with the table top at `z = 0`, and its heading θ in radians
//! counter-clockwise about world `z` seen from above. An [`ImageState`] is
//! what the positioner regulates: the target centroid `(u, v)` in the
//! eye-in-hand image, the side-camera gap `w`, and the target angle θ.
//!
//! ```
//! use vgr_types::{ImageState, WorldOffset, WorldPose};
//!
//! let home = WorldPose::new(0.0, 0.0, 200.0, 0.0);
//! let there = home + WorldOffset::new(10.0, 0.0, -50.0, 0.25);
//! assert_eq!(there.to_array(), [10.0, 0.0, 150.0, 0.25]);
//! assert!(!ImageState::new(f64::NAN, 0.0, 0.0, 0.0).is_finite());
//! ```

/// A 4-DOF tool pose in the world: position in mm, rotation about world `z`
/// in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorldPose {
    /// mm.
    pub x: f64,
    /// mm.
    pub y: f64,
    /// mm, height of the tool point above the table.
    pub z: f64,
    /// rad, counter-clockwise seen from above.
    pub theta: f64,
}

/// A 4-DOF motion in the world frame: mm and rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorldOffset {
    /// mm.
    pub dx: f64,
    /// mm.
    pub dy: f64,
    /// mm.
    pub dz: f64,
    /// rad.
    pub dtheta: f64,
}

/// The image features the positioner regulates: `(u, v)` the target centroid
/// in the eye-in-hand image (px), `w` the side-camera gap between gripper and
/// part top (px), `theta` the target angle in the eye-in-hand image (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImageState {
    /// px, right.
    pub u: f64,
    /// px, down.
    pub v: f64,
    /// px, side camera.
    pub w: f64,
    /// rad.
    pub theta: f64,
}

macro_rules! four_components {
    ($t:ident, $a:ident, $b:ident, $c:ident, $d:ident) => {
        impl $t {
            /// Creates a value from its four components.
            pub const fn new($a: f64, $b: f64, $c: f64, $d: f64) -> Self {
                Self { $a, $b, $c, $d }
            }

            /// The components as an array, in declaration order.
            pub const fn to_array(&self) -> [f64; 4] {
                [self.$a, self.$b, self.$c, self.$d]
            }

            /// Builds a value from an array, in declaration order.
            pub const fn from_array(v: [f64; 4]) -> Self {
                Self::new(v[0], v[1], v[2], v[3])
            }

            /// True when every component is finite.
            pub fn is_finite(&self) -> bool {
                self.$a.is_finite()
                    && self.$b.is_finite()
                    && self.$c.is_finite()
                    && self.$d.is_finite()
            }
        }

        impl From<[f64; 4]> for $t {
            fn from(value: [f64; 4]) -> Self {
                Self::from_array(value)
            }
        }

        impl From<$t> for [f64; 4] {
            fn from(value: $t) -> Self {
                value.to_array()
            }
        }

        #[cfg(feature = "nalgebra")]
        impl $t {
            /// The components as a column vector, in declaration order.
            pub fn to_vector(&self) -> nalgebra::Vector4<f64> {
                nalgebra::Vector4::new(self.$a, self.$b, self.$c, self.$d)
            }

            /// Builds a value from a column vector, in declaration order.
            pub fn from_vector(v: &nalgebra::Vector4<f64>) -> Self {
                Self::new(v[0], v[1], v[2], v[3])
            }
        }

        #[cfg(feature = "nalgebra")]
        impl From<$t> for nalgebra::Vector4<f64> {
            fn from(value: $t) -> Self {
                value.to_vector()
            }
        }

        #[cfg(feature = "nalgebra")]
        impl From<nalgebra::Vector4<f64>> for $t {
            fn from(value: nalgebra::Vector4<f64>) -> Self {
                Self::from_vector(&value)
            }
        }
    };
}

four_components!(WorldPose, x, y, z, theta);
four_components!(WorldOffset, dx, dy, dz, dtheta);
four_components!(ImageState, u, v, w, theta);

impl ImageState {
    /// The image angle `theta` of this crate (counter-clockwise as the image
    /// is displayed, `atan2(−Δv, Δu)`) from an angle measured in pixel
    /// coordinates from `+u` toward `+v` (clockwise on screen,
    /// `atan2(Δv, Δu)`), which is how `vgr_vision::Blob::orientation`,
    /// `vgr_vision::polygon_angle` and `vgr_grasp::Grasp::angle` are measured:
    /// `theta = −angle`. A blob orientation in `(−π/2, π/2]` becomes a
    /// `theta` in `[−π/2, π/2)`.
    ///
    /// ```
    /// use vgr_types::ImageState;
    /// // A bar whose right end is lower on screen (+v) than its left end:
    /// // vision reads +0.3 rad, the displayed (counter-clockwise) angle is −0.3.
    /// let theta = ImageState::theta_from_pixel_angle(0.3);
    /// assert_eq!(theta, -0.3);
    /// assert_eq!(ImageState::pixel_angle_from_theta(theta), 0.3);
    /// ```
    pub fn theta_from_pixel_angle(angle: f64) -> f64 {
        -angle
    }

    /// The inverse of [`ImageState::theta_from_pixel_angle`]: a pixel-space
    /// angle (from `+u` toward `+v`) from this crate's `theta`.
    pub fn pixel_angle_from_theta(theta: f64) -> f64 {
        -theta
    }
}

impl WorldPose {
    /// This pose moved by `offset`.
    pub fn offset_by(&self, offset: &WorldOffset) -> WorldPose {
        WorldPose::new(
            self.x + offset.dx,
            self.y + offset.dy,
            self.z + offset.dz,
            self.theta + offset.dtheta,
        )
    }

    /// The offset that takes `self` to `other`.
    pub fn offset_to(&self, other: &WorldPose) -> WorldOffset {
        WorldOffset::new(
            other.x - self.x,
            other.y - self.y,
            other.z - self.z,
            other.theta - self.theta,
        )
    }
}

impl std::ops::Add<WorldOffset> for WorldPose {
    type Output = WorldPose;
    fn add(self, rhs: WorldOffset) -> WorldPose {
        self.offset_by(&rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_invert_and_arrays_round_trip() {
        let a = WorldPose::new(1.0, -2.0, 30.0, 0.5);
        let b = WorldPose::new(-4.0, 6.0, 10.0, -1.0);
        let o = a.offset_to(&b);
        assert_eq!(o, WorldOffset::new(-5.0, 8.0, -20.0, -1.5));
        assert_eq!(a + o, b);
        assert_eq!(WorldPose::from(b.to_array()), b);
        assert!(!WorldPose::new(0.0, f64::INFINITY, 0.0, 0.0).is_finite());
    }
}

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
