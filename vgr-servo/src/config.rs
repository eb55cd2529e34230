//! Servo limits: tolerances, iteration limit, step limit, workspace envelope.

use vgr_kinematics::{WorldOffset, WorldPose};

use crate::error::{ServoError, ensure_finite};

/// The box of tool poses no command may leave (world mm and rad).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Envelope {
    /// Lowest allowed pose `(x, y, z, θ)`.
    pub min: WorldPose,
    /// Highest allowed pose `(x, y, z, θ)`.
    pub max: WorldPose,
}

impl Default for Envelope {
    /// Inside the default simulated arm's workspace: x within ±200 mm, y
    /// within ±220 mm, z from 30 mm (fingertips clear of low parts while
    /// positioning; grasping descends outside the servo) to 300 mm, θ within ±π.
    fn default() -> Self {
        Self {
            min: WorldPose::new(-200.0, -220.0, 30.0, -std::f64::consts::PI),
            max: WorldPose::new(200.0, 220.0, 300.0, std::f64::consts::PI),
        }
    }
}

impl Envelope {
    /// True when `pose` lies inside the envelope (bounds included).
    pub fn contains(&self, pose: &WorldPose) -> bool {
        let p = pose.to_vector();
        let lo = self.min.to_vector();
        let hi = self.max.to_vector();
        (0..4).all(|i| p[i] >= lo[i] && p[i] <= hi[i])
    }

    /// True when every pose of `inner` lies inside this envelope.
    pub fn contains_envelope(&self, inner: &Envelope) -> bool {
        self.contains(&inner.min) && self.contains(&inner.max)
    }

    /// Checks that every bound is finite and `min ≤ max`.
    pub fn validate(&self) -> Result<(), ServoError> {
        if !self.min.is_finite() || !self.max.is_finite() {
            return Err(ServoError::NotFinite {
                name: "envelope",
                value: f64::NAN,
            });
        }
        let lo = self.min.to_vector();
        let hi = self.max.to_vector();
        if (0..4).any(|i| lo[i] > hi[i]) {
            return Err(ServoError::InvalidConfig {
                name: "envelope",
                reason: format!("min {:?} exceeds max {:?}", self.min, self.max),
            });
        }
        Ok(())
    }
}

/// Tolerances and limits of the servo loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ServoConfig {
    /// Converged when `|e|` is at most this on `u`, `v` and `w`, px
    /// (thesis §8.1.2.2: ±5 px on every controlled axis).
    pub tolerance_px: f64,
    /// Converged on θ when `|e_θ|` is at most this, rad (only when
    /// `control_theta`).
    pub tolerance_rad: f64,
    /// Regulate θ too. Off by default: the thesis isolates x, y, z first and
    /// turns to the grasp angle afterwards (§8.1.1); a round part has no angle.
    pub control_theta: bool,
    /// Servo iterations allowed (moves, including the computed move) before
    /// the run ends `NotConverged`; `1..=`[`MAX_ITERATIONS`].
    pub max_iterations: usize,
    /// Largest translation of one servo step, mm; longer commands are
    /// shortened along their direction.
    pub max_step_mm: f64,
    /// Largest rotation of one servo step, rad.
    pub max_step_rad: f64,
    /// Largest translation of the computed-kinematics move, mm.
    pub max_computed_move_mm: f64,
    /// The run ends `Diverging` after the RMS error grew this many
    /// consecutive steps; `1..=`[`MAX_ITERATIONS`].
    pub diverging_after: usize,
    /// No commanded pose may leave this box; such a command ends the run
    /// `Unsafe` and is not sent.
    pub envelope: Envelope,
}

/// Most servo iterations a run may be allowed: a run always ends (the
/// thesis converged in under 10; at the thesis' 1.5 Hz this is 11 minutes).
pub const MAX_ITERATIONS: usize = 1000;

impl Default for ServoConfig {
    fn default() -> Self {
        Self {
            tolerance_px: 5.0,
            tolerance_rad: 2f64.to_radians(),
            control_theta: false,
            max_iterations: 30,
            max_step_mm: 60.0,
            max_step_rad: 0.5,
            max_computed_move_mm: 300.0,
            diverging_after: 3,
            envelope: Envelope::default(),
        }
    }
}

impl ServoConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ServoError> {
        for (name, value) in [
            ("tolerance_px", self.tolerance_px),
            ("tolerance_rad", self.tolerance_rad),
            ("max_step_mm", self.max_step_mm),
            ("max_step_rad", self.max_step_rad),
            ("max_computed_move_mm", self.max_computed_move_mm),
        ] {
            let v = ensure_finite(name, value)?;
            if v <= 0.0 {
                return Err(ServoError::InvalidConfig {
                    name,
                    reason: format!("must be positive, got {v}"),
                });
            }
        }
        for (name, value) in [
            ("max_iterations", self.max_iterations),
            ("diverging_after", self.diverging_after),
        ] {
            if !(1..=MAX_ITERATIONS).contains(&value) {
                return Err(ServoError::InvalidConfig {
                    name,
                    reason: format!("must be in 1..={MAX_ITERATIONS}, got {value}"),
                });
            }
        }
        self.envelope.validate()
    }
}

/// Shortens `offset` along its direction so its translation is at most
/// `max_mm` and its rotation at most `max_rad`. Returns the offset and
/// whether it was shortened.
pub(crate) fn limit_offset(offset: WorldOffset, max_mm: f64, max_rad: f64) -> (WorldOffset, bool) {
    let translation =
        (offset.dx * offset.dx + offset.dy * offset.dy + offset.dz * offset.dz).sqrt();
    let mut factor: f64 = 1.0;
    if translation > max_mm {
        factor = factor.min(max_mm / translation);
    }
    if offset.dtheta.abs() > max_rad {
        factor = factor.min(max_rad / offset.dtheta.abs());
    }
    if factor < 1.0 {
        (
            WorldOffset::new(
                offset.dx * factor,
                offset.dy * factor,
                offset.dz * factor,
                offset.dtheta * factor,
            ),
            true,
        )
    } else {
        (offset, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 14, D6: an unbounded iteration count let a run go on for ever.
    #[test]
    fn iteration_counts_are_bounded() {
        for (max_iterations, diverging_after) in [(usize::MAX, 3), (30, usize::MAX), (0, 3)] {
            let config = ServoConfig {
                max_iterations,
                diverging_after,
                ..ServoConfig::default()
            };
            assert!(
                matches!(config.validate(), Err(ServoError::InvalidConfig { .. })),
                "{max_iterations} {diverging_after}"
            );
        }
        let at_bound = ServoConfig {
            max_iterations: MAX_ITERATIONS,
            diverging_after: MAX_ITERATIONS,
            ..ServoConfig::default()
        };
        assert!(at_bound.validate().is_ok());
    }
}
