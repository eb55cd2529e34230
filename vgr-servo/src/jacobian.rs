//! The boundary between the servo law and the geometry: the inverse feature
//! Jacobian.

use nalgebra::Matrix4;
use vgr_kinematics::{ImageState, KinematicsError, ServoGeometry};

/// The inverse feature Jacobian `J⁻¹(s)`: the tool motion `(dx, dy, dz, dθ)`
/// (world mm and rad) that changes the image state by a given small
/// `(du, dv, dw, dθ)` (px and rad), evaluated at the image state `s`.
///
/// `J = ∂s/∂pose` is the interaction matrix of thesis §4.2; this trait asks
/// for its inverse, which is the plant model of the PD law (Fig. 10).
/// `tool_theta` is the tool heading (rad): the world `x`/`y` columns turn
/// with the camera.
pub trait FeatureJacobian {
    /// `J⁻¹(s)` at heading `tool_theta`, rows `(x, y, z, θ)`, columns `(u, v, w, θ)`.
    fn inverse_jacobian(
        &self,
        s: &ImageState,
        tool_theta: f64,
    ) -> Result<Matrix4<f64>, KinematicsError>;
}

impl<T: FeatureJacobian + ?Sized> FeatureJacobian for &T {
    fn inverse_jacobian(
        &self,
        s: &ImageState,
        tool_theta: f64,
    ) -> Result<Matrix4<f64>, KinematicsError> {
        (**self).inverse_jacobian(s, tool_theta)
    }
}

impl<T: FeatureJacobian + ?Sized> FeatureJacobian for Box<T> {
    fn inverse_jacobian(
        &self,
        s: &ImageState,
        tool_theta: f64,
    ) -> Result<Matrix4<f64>, KinematicsError> {
        (**self).inverse_jacobian(s, tool_theta)
    }
}

/// The derived 4-DOF interaction matrix of `vgr-kinematics`, evaluated with
/// the depth estimated from `w` and the given heading.
impl FeatureJacobian for ServoGeometry {
    fn inverse_jacobian(
        &self,
        s: &ImageState,
        tool_theta: f64,
    ) -> Result<Matrix4<f64>, KinematicsError> {
        vgr_kinematics::inverse_jacobian(s, &self.at_heading(tool_theta))
    }
}

/// A Jacobian that does not depend on the state: the parallel-projection
/// model of thesis Eq. 18, and a convenient plant for tests.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ConstantJacobian {
    inverse: Matrix4<f64>,
}

impl ConstantJacobian {
    /// From the interaction matrix `J` (`∂s/∂pose`); fails when `J` is
    /// singular or not finite.
    pub fn from_interaction(j: &Matrix4<f64>) -> Result<Self, KinematicsError> {
        if j.iter().any(|x| !x.is_finite()) {
            return Err(KinematicsError::NotFinite {
                name: "interaction matrix",
                value: f64::NAN,
            });
        }
        let determinant = j.determinant();
        let scale = j.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        if determinant.abs() <= 1e-12 * scale.powi(4) {
            return Err(KinematicsError::Singular { determinant });
        }
        let finite = |m: &Matrix4<f64>| m.iter().all(|x| x.is_finite());
        let inverse = match j.try_inverse() {
            Some(inverse) if finite(&inverse) => inverse,
            // Entries near the float limits over- or underflow the
            // determinant (5.7e-78·I gives an infinite inverse): invert J
            // scaled to unit size, then undo the scale.
            _ => (j / scale)
                .try_inverse()
                .map(|inverse| inverse / scale)
                .filter(finite)
                .ok_or(KinematicsError::Singular { determinant })?,
        };
        Ok(Self { inverse })
    }

    /// The inverse Jacobian this model returns.
    pub fn inverse(&self) -> &Matrix4<f64> {
        &self.inverse
    }
}

impl FeatureJacobian for ConstantJacobian {
    fn inverse_jacobian(
        &self,
        _s: &ImageState,
        _tool_theta: f64,
    ) -> Result<Matrix4<f64>, KinematicsError> {
        Ok(self.inverse)
    }
}
