//! The linear (look-and-move) calibration of §4.1: image-to-world slopes,
//! the camera's misalignment angle from the drift of one image axis while
//! the tool moves along the other (Fig. 7), the z scale from `w`, and the
//! second-degree depth compensation polynomial of Eq. 17.

use nalgebra::{DMatrix, DVector};

use crate::ComputedKinematics;
use crate::calibration::{CalibrationSample, check_samples, least_squares, offset_to_desired};
use crate::error::{KinematicsError, ensure_finite};
use vgr_types::{ImageState, WorldOffset};

/// `w = constant + per_mm·z + linear·u + quadratic·u²`: the side-camera
/// gap as a function of the tool height `z` and of the eye-in-hand `u`,
/// which stands in for the distance from the side camera (Eq. 17: the
/// apparent height of a fixed part changes with it through perspective).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DepthPolynomial {
    /// px.
    pub constant: f64,
    /// The z scale: px of `w` per mm of tool height.
    pub per_mm: f64,
    /// px per px of `u`.
    pub linear: f64,
    /// px per px² of `u`.
    pub quadratic: f64,
}

impl DepthPolynomial {
    /// The `w` predicted at tool height `z` and image column `u`.
    pub fn w(&self, z: f64, u: f64) -> f64 {
        self.constant + self.per_mm * z + self.linear * u + self.quadratic * u * u
    }
}

/// A linear image-to-world calibration (§4.1), valid at the tool heading it
/// was recorded at.
///
/// The model, for the tool at `(x, y, z)` and the calibration target fixed:
///
/// ```text
/// u = u₀ − s_x·cos α·x − s_y·sin α·y + k_u·z
/// v = v₀ − s_x·sin α·x + s_y·cos α·y + k_v·z
/// w = DepthPolynomial(z, u)
/// ```
///
/// `s_x`, `s_y` are the slopes (px/mm), `α` the misalignment between the
/// image axes and the world axes (the arctangent of the drift of `v` over
/// the move in `u` when only `x` changes, Fig. 7), `k_u`, `k_v` the image
/// drift per mm of height. All are found by least squares over the samples
/// (the regression of each image coordinate on the pose is the drift
/// measurement of Fig. 7 done over the whole grid at once).
///
/// ```
/// use vgr_kinematics::{
///     CalibrationSample, ComputedKinematics, LinearCalibration, PinholeCamera, SideCamera,
///     WorldPose, point_image_state,
/// };
/// use nalgebra::Point3;
/// let (camera, side) = (PinholeCamera::default(), SideCamera::default());
/// let target = Point3::new(0.0, 0.0, 10.0);
/// let mut samples = Vec::new();
/// for i in 0..5 {
///     for j in 0..5 {
///         for k in 0..3 {
///             let pose = WorldPose::new(
///                 -40.0 + 5.0 * f64::from(i - 2),
///                 5.0 * f64::from(j - 2),
///                 100.0 + 5.0 * f64::from(k),
///                 0.0,
///             );
///             let state = point_image_state(&camera, &side, &target, 0.0, &pose)?;
///             samples.push(CalibrationSample::new(pose, state));
///         }
///     }
/// }
/// let desired = samples[37].state;
/// let linear = LinearCalibration::fit(&samples, &desired)?;
/// let offset = linear.target_offset(&samples[0].state)?;
/// // From sample 0 the move to the desired pose is about (+10, +10, +5) mm.
/// assert!((offset.dx - 10.0).abs() < 0.5 && (offset.dz - 5.0).abs() < 0.5);
/// # Ok::<(), vgr_kinematics::KinematicsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearCalibration {
    u0: f64,
    v0: f64,
    slope_x: f64,
    slope_y: f64,
    angle: f64,
    drift_per_mm: [f64; 2],
    depth: DepthPolynomial,
    heading: f64,
    desired: ImageState,
    reference: [f64; 3],
}

impl LinearCalibration {
    /// Fits the calibration to `samples` (at least 8, spread in x, y and z)
    /// for the `desired` image state: [`target_offset`] then returns the move
    /// to the pose where the target is seen at `desired`.
    ///
    /// Errors: `Degenerate` for too few, non-finite, collinear samples or
    /// samples without spread in x, y, z or u; `NotFinite` for a bad
    /// `desired`.
    ///
    /// [`target_offset`]: ComputedKinematics::target_offset
    pub fn fit(
        samples: &[CalibrationSample],
        desired: &ImageState,
    ) -> Result<Self, KinematicsError> {
        check_samples(samples, 8)?;
        if !desired.is_finite() {
            return Err(KinematicsError::NotFinite {
                name: "desired state",
                value: f64::NAN,
            });
        }
        let n = samples.len();
        let pose_design = DMatrix::from_fn(n, 4, |r, c| {
            let p = &samples[r].pose;
            [1.0, p.x, p.y, p.z][c]
        });
        let us = DVector::from_iterator(n, samples.iter().map(|s| s.state.u));
        let vs = DVector::from_iterator(n, samples.iter().map(|s| s.state.v));
        let ws = DVector::from_iterator(n, samples.iter().map(|s| s.state.w));
        let a_u = least_squares(pose_design.clone(), &us, "u on the tool pose")?;
        let a_v = least_squares(pose_design, &vs, "v on the tool pose")?;
        let depth_design = DMatrix::from_fn(n, 4, |r, c| {
            let (z, u) = (samples[r].pose.z, samples[r].state.u);
            [1.0, z, u, u * u][c]
        });
        let b = least_squares(depth_design, &ws, "w on z and u (Eq. 17)")?;

        // Columns of the image response to x and to y moves (see the type docs).
        let (a_ux, a_vx, a_uy, a_vy) = (a_u[1], a_v[1], a_u[2], a_v[2]);
        let slope_x = a_ux.hypot(a_vx);
        let slope_y = a_uy.hypot(a_vy);
        let angle_x = (-a_vx).atan2(-a_ux);
        let angle_y = (-a_uy).atan2(a_vy);
        let angle = (angle_x.sin() + angle_y.sin()).atan2(angle_x.cos() + angle_y.cos());
        let depth = DepthPolynomial {
            constant: b[0],
            per_mm: b[1],
            linear: b[2],
            quadratic: b[3],
        };
        let heading = samples.iter().map(|s| s.pose.theta).sum::<f64>() / n as f64;
        let mut calibration = Self {
            u0: a_u[0],
            v0: a_v[0],
            slope_x,
            slope_y,
            angle,
            drift_per_mm: [a_u[3], a_v[3]],
            depth,
            heading,
            desired: *desired,
            reference: [0.0; 3],
        };
        let min_slope = 1e-9 * (slope_x.max(slope_y)).max(1e-300);
        if !(slope_x > min_slope && slope_y > min_slope && depth.per_mm.abs() > 1e-12) {
            return Err(KinematicsError::Degenerate(format!(
                "slopes {slope_x}, {slope_y} px/mm and z scale {} px/mm do not invert",
                depth.per_mm
            )));
        }
        calibration.reference = calibration.position_seeing(desired)?;
        Ok(calibration)
    }

    /// Slope of the image along the world `x` motion, px/mm.
    pub fn slope_x(&self) -> f64 {
        self.slope_x
    }

    /// Slope of the image along the world `y` motion, px/mm.
    pub fn slope_y(&self) -> f64 {
        self.slope_y
    }

    /// Misalignment between image and world axes at the calibration
    /// heading, rad (the mount yaw for a heading of 0).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// The z scale and depth compensation polynomial for `w`.
    pub fn depth_polynomial(&self) -> &DepthPolynomial {
        &self.depth
    }

    /// Image drift `[du/dz, dv/dz]`, px/mm.
    pub fn drift_per_mm(&self) -> [f64; 2] {
        self.drift_per_mm
    }

    /// The mean tool heading of the samples, rad: the offsets are valid for
    /// a tool at this heading.
    pub fn heading(&self) -> f64 {
        self.heading
    }

    /// The desired image state the offsets lead to.
    pub fn desired(&self) -> &ImageState {
        &self.desired
    }

    /// The tool position `(x, y, z)` (calibration-target frame, mm) at which
    /// the target is seen at `s`, by inverting the model.
    pub fn position_seeing(&self, s: &ImageState) -> Result<[f64; 3], KinematicsError> {
        ensure_finite("u", s.u)?;
        ensure_finite("v", s.v)?;
        ensure_finite("w", s.w)?;
        let d = &self.depth;
        let z = (s.w - d.constant - d.linear * s.u - d.quadratic * s.u * s.u) / d.per_mm;
        let ru = s.u - self.u0 - self.drift_per_mm[0] * z;
        let rv = s.v - self.v0 - self.drift_per_mm[1] * z;
        let (sin, cos) = self.angle.sin_cos();
        // Inverse of [[−s_x c, −s_y s], [−s_x s, s_y c]] (determinant −s_x s_y).
        let x = (-cos * ru - sin * rv) / self.slope_x;
        let y = (-sin * ru + cos * rv) / self.slope_y;
        let p = [x, y, z];
        if p.iter().all(|c| c.is_finite()) {
            Ok(p)
        } else {
            Err(KinematicsError::NotFinite {
                name: "calibrated position",
                value: f64::NAN,
            })
        }
    }
}

impl ComputedKinematics for LinearCalibration {
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError> {
        offset_to_desired(s, &self.desired, self.reference, |s| {
            self.position_seeing(s)
        })
    }
}
