//! What a calibration is fitted from: tool poses paired with the image state
//! seen there, recorded over one target at a fixed place.

use nalgebra::{DMatrix, DVector};

use crate::error::{KinematicsError, ensure_finite};
use vgr_types::{ImageState, WorldOffset, WorldPose};

/// One calibration measurement: the arm at `pose` saw the (fixed) target at
/// `state`.
///
/// A calibration learns the map from the image state to the tool pose that
/// sees it. Because the target did not move while the samples were taken,
/// the offset that brings the tool from where it sees `s` to where it sees
/// the desired state `s_d` is `pose(s_d) − pose(s)`: the same for any target
/// (translation invariance), which is what
/// [`ComputedKinematics::target_offset`](crate::ComputedKinematics) returns.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationSample {
    /// Tool pose reported by the arm.
    pub pose: WorldPose,
    /// Image state measured at that pose.
    pub state: ImageState,
}

impl CalibrationSample {
    /// A sample from its parts.
    pub const fn new(pose: WorldPose, state: ImageState) -> Self {
        Self { pose, state }
    }
}

/// Rejects sample sets that are too small or contain non-finite values.
pub(crate) fn check_samples(
    samples: &[CalibrationSample],
    minimum: usize,
) -> Result<(), KinematicsError> {
    if samples.len() < minimum {
        return Err(KinematicsError::Degenerate(format!(
            "{} samples, need at least {minimum}",
            samples.len()
        )));
    }
    if let Some(i) = samples
        .iter()
        .position(|s| !(s.pose.is_finite() && s.state.is_finite()))
    {
        return Err(KinematicsError::Degenerate(format!(
            "sample {i} is not finite: {:?}",
            samples[i]
        )));
    }
    Ok(())
}

/// The offset both calibrations return (translation invariance, see
/// [`CalibrationSample`]): from the tool position that sees the target at
/// `s` to `reference`, the one that sees it at the desired state; the image
/// angle turns against the tool one to one (§4.1).
pub(crate) fn offset_to_desired(
    s: &ImageState,
    desired: &ImageState,
    reference: [f64; 3],
    position_seeing: impl FnOnce(&ImageState) -> Result<[f64; 3], KinematicsError>,
) -> Result<WorldOffset, KinematicsError> {
    ensure_finite("theta", s.theta)?;
    let p = position_seeing(s)?;
    Ok(WorldOffset::new(
        reference[0] - p[0],
        reference[1] - p[1],
        reference[2] - p[2],
        wrap_angle(s.theta - desired.theta),
    ))
}

/// Wraps an angle to `(−π, π]`.
pub(crate) fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// Least-squares solution of `design · x ≈ rhs`, refusing a design whose
/// columns (scaled to unit norm) are nearly dependent.
pub(crate) fn least_squares(
    design: DMatrix<f64>,
    rhs: &DVector<f64>,
    what: &str,
) -> Result<DVector<f64>, KinematicsError> {
    let mut design = design;
    let mut norms = Vec::with_capacity(design.ncols());
    for mut column in design.column_iter_mut() {
        let norm = column.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(KinematicsError::Degenerate(format!(
                "{what}: a regressor is identically zero"
            )));
        }
        column /= norm;
        norms.push(norm);
    }
    let svd = design.svd(true, true);
    let max = svd.singular_values.max();
    let min = svd.singular_values.min();
    if min.is_nan() || min <= 1e-9 * max {
        return Err(KinematicsError::Degenerate(format!(
            "{what}: samples do not determine the fit (collinear or constant; singular value ratio {:e})",
            min / max
        )));
    }
    let mut x = svd
        .solve(rhs, 0.0)
        .map_err(|e| KinematicsError::Degenerate(format!("{what}: {e}")))?;
    for (xi, n) in x.iter_mut().zip(norms) {
        *xi /= n;
    }
    Ok(x)
}
