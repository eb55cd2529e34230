//! The neural calibration of §6.2: a 3-25-3 backpropagation network from
//! `(u, v, w)` to the tool position, with θ passed one to one, that refuses
//! states outside the region it was trained on.

use vgr_nn::{Dataset, Mlp, TrainConfig, TrainReport};

use crate::ComputedKinematics;
use crate::calibration::{CalibrationSample, check_samples, offset_to_desired};
use crate::error::{KinematicsError, ensure_finite};
use vgr_types::{ImageState, WorldOffset};

/// How to build a [`NeuralCalibration`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NeuralConfig {
    /// Hidden-layer width (25 in the thesis).
    pub hidden: usize,
    /// Seed of the initial weights.
    pub seed: u64,
    /// Training parameters (thesis: η = 0.15, target error 0.02).
    pub train: TrainConfig,
    /// The accepted input domain is the training data's per-axis range
    /// widened by this fraction of the range on each side.
    pub domain_margin: f64,
}

impl Default for NeuralConfig {
    /// 25 hidden nodes, seed 1, the default [`TrainConfig`], a 2 % margin.
    fn default() -> Self {
        Self {
            hidden: 25,
            seed: 1,
            train: TrainConfig::default(),
            domain_margin: 0.02,
        }
    }
}

/// The accepted range of each input, `[min, max]` for `u`, `v`, `w`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct InputDomain {
    /// `[min, max]` of `u`, px.
    pub u: [f64; 2],
    /// `[min, max]` of `v`, px.
    pub v: [f64; 2],
    /// `[min, max]` of `w`, px.
    pub w: [f64; 2],
}

impl InputDomain {
    /// `Err(OutOfDomain)` naming the first axis of `s` outside the domain.
    pub fn check(&self, s: &ImageState) -> Result<(), KinematicsError> {
        for (axis, value, [min, max]) in
            [("u", s.u, self.u), ("v", s.v, self.v), ("w", s.w, self.w)]
        {
            ensure_finite(axis, value)?;
            if !(min..=max).contains(&value) {
                return Err(KinematicsError::OutOfDomain {
                    axis,
                    value,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }
}

/// Computed kinematics by a trained network (§6.2).
///
/// The network maps `(u, v, w)` to the tool position at which the (fixed)
/// calibration target is seen that way; the offset returned is the
/// difference to the position for the desired state, and `dθ` is the image
/// angle error one to one. States outside the training domain are refused
/// with `OutOfDomain` so a caller can fall back to the
/// [`LinearCalibration`](crate::LinearCalibration) (the thesis' trial 8 went
/// 68 px wrong for want of this check).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NeuralCalibration {
    network: Mlp,
    domain: InputDomain,
    desired: ImageState,
    reference: [f64; 3],
    report: TrainReport,
}

impl NeuralCalibration {
    /// Trains a calibration on `samples` for the `desired` image state.
    ///
    /// Errors: `Degenerate` for fewer than 8 or non-finite samples or an
    /// input axis without spread, `InvalidParameter` for a bad config,
    /// `OutOfDomain` when `desired` lies outside the sampled region,
    /// `Network` when training fails.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use vgr_kinematics::{
    ///     CalibrationSample, ComputedKinematics, KinematicsError, NeuralCalibration,
    ///     NeuralConfig, PinholeCamera, SideCamera, TwoBoxWorkspace, WorldPose, point_image_state,
    /// };
    /// let (camera, side) = (PinholeCamera::default(), SideCamera::default());
    /// let target = Point3::new(0.0, 0.0, 10.0);
    /// // A small two-box plan above the target (the thesis uses 2000 + 1000).
    /// let mut plan = TwoBoxWorkspace::with_seed(3);
    /// (plan.upper.count, plan.lower.count) = (150, 100);
    /// let base = WorldPose::new(-40.0, 0.0, 40.0, 0.0);
    /// let samples = plan
    ///     .sample(&base)?
    ///     .into_iter()
    ///     .map(|pose| Ok(CalibrationSample::new(pose, point_image_state(&camera, &side, &target, 0.0, &pose)?)))
    ///     .collect::<Result<Vec<_>, KinematicsError>>()?;
    /// let desired = point_image_state(&camera, &side, &target, 0.0, &base)?;
    /// let mut config = NeuralConfig { hidden: 10, ..NeuralConfig::default() };
    /// config.train.max_epochs = 300;
    /// let neural = NeuralCalibration::fit(&samples, &desired, &config)?;
    /// // From a sampled pose, the move goes back towards the base pose.
    /// let far = samples[0];
    /// let offset = neural.target_offset(&far.state)?;
    /// let (ex, ey) = (base.x - far.pose.x, base.y - far.pose.y);
    /// assert!(offset.dx * ex + offset.dy * ey > 0.0);
    /// // A state the plan never showed is refused, so a caller can fall back.
    /// let mut outside = desired;
    /// outside.u += 10_000.0;
    /// assert!(matches!(neural.target_offset(&outside), Err(KinematicsError::OutOfDomain { .. })));
    /// # Ok::<(), KinematicsError>(())
    /// ```
    pub fn fit(
        samples: &[CalibrationSample],
        desired: &ImageState,
        config: &NeuralConfig,
    ) -> Result<Self, KinematicsError> {
        check_samples(samples, 8)?;
        if !(config.domain_margin.is_finite() && config.domain_margin >= 0.0) {
            return Err(KinematicsError::InvalidParameter {
                name: "domain_margin",
                reason: format!(
                    "must be finite and non-negative, got {}",
                    config.domain_margin
                ),
            });
        }
        if config.hidden == 0 {
            return Err(KinematicsError::InvalidParameter {
                name: "hidden",
                reason: "need at least one hidden node".into(),
            });
        }
        let network_error = |e: vgr_nn::NnError| KinematicsError::Network(e.to_string());
        let domain = InputDomain {
            u: range(samples.iter().map(|s| s.state.u), "u", config.domain_margin)?,
            v: range(samples.iter().map(|s| s.state.v), "v", config.domain_margin)?,
            w: range(samples.iter().map(|s| s.state.w), "w", config.domain_margin)?,
        };
        ensure_finite("desired theta", desired.theta)?;
        domain.check(desired)?;
        let mut data = Dataset::new(3, 3).map_err(network_error)?;
        for s in samples {
            data.push(
                &[s.state.u, s.state.v, s.state.w],
                &[s.pose.x, s.pose.y, s.pose.z],
            )
            .map_err(network_error)?;
        }
        let mut network = Mlp::new(&[3, config.hidden, 3], config.seed).map_err(network_error)?;
        let report = network.train(&data, &config.train).map_err(network_error)?;
        let reference = position(&network, desired)?;
        Ok(Self {
            network,
            domain,
            desired: *desired,
            reference,
            report,
        })
    }

    /// The trained network.
    pub fn network(&self) -> &Mlp {
        &self.network
    }

    /// How training went (the convergence profile of Fig. 19).
    pub fn report(&self) -> &TrainReport {
        &self.report
    }

    /// The accepted input domain.
    pub fn domain(&self) -> &InputDomain {
        &self.domain
    }

    /// The desired image state the offsets lead to.
    pub fn desired(&self) -> &ImageState {
        &self.desired
    }

    /// The tool position (calibration-target frame, mm) at which the target
    /// is seen at `s`, if `s` is inside the domain.
    pub fn position_seeing(&self, s: &ImageState) -> Result<[f64; 3], KinematicsError> {
        self.domain.check(s)?;
        position(&self.network, s)
    }
}

fn position(network: &Mlp, s: &ImageState) -> Result<[f64; 3], KinematicsError> {
    let y = network
        .forward(&[s.u, s.v, s.w])
        .map_err(|e| KinematicsError::Network(e.to_string()))?;
    match y[..] {
        [x, y, z] => Ok([x, y, z]),
        _ => Err(KinematicsError::Network(format!(
            "network gives {} outputs, expected 3",
            y.len()
        ))),
    }
}

/// `[min, max]` of `values` widened by `margin` of the range on each side.
fn range(
    values: impl Iterator<Item = f64>,
    axis: &'static str,
    margin: f64,
) -> Result<[f64; 2], KinematicsError> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let span = hi - lo;
    if span.is_nan() || span <= 1e-9 * (lo.abs() + hi.abs()).max(1.0) {
        return Err(KinematicsError::Degenerate(format!(
            "input {axis} does not vary over the samples"
        )));
    }
    Ok([lo - margin * span, hi + margin * span])
}

impl ComputedKinematics for NeuralCalibration {
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError> {
        offset_to_desired(s, &self.desired, self.reference, |s| {
            self.position_seeing(s)
        })
    }
}
