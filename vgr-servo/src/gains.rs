//! PD gains and the two-level gain schedule of thesis §4.3 (Table 1).
//!
//! # Units: what a gain means here
//!
//! The thesis applies its gains to its own units (the RAPL-3 controller's
//! increments), so its numbers cannot be used as they stand. In `vgr` the
//! command is `Δpose = −J⁻¹(s)·(Kp·e + Kd·(e − e_prev))` with `e = s − s*` in
//! px (and rad for θ) and `J⁻¹` the inverse interaction matrix, so
//! `J⁻¹·e` is already the full (Gauss–Newton) step that would cancel the error
//! on an exact linear plant. A gain is therefore dimensionless: `Kp = 1`,
//! `Kd = 0` is a dead-beat step, `Kp + 2·Kd > 2` is unstable on an exact plant.
//!
//! On that plant each axis obeys `e[k+1] = (1 − Kp − Kd)·e[k] + Kd·e[k−1]`
//! (times the plant-gain error `g` of the Jacobian model), with roots of
//! `z² − (1 − g(Kp + Kd))·z − g·Kd = 0`. Because the product of the roots is
//! `−g·Kd`, any positive `Kd` adds an alternating mode: this is the
//! underdamped high-gain behaviour the thesis reports.
//!
//! [`GainSchedule::thesis`] keeps Table 1's values and ratios and multiplies
//! them by [`THESIS_GAIN_SCALE`] = 0.08. That scale was chosen by sweeping it
//! over 0.05–0.12 against a linear plant with a ±20 % Jacobian gain error and
//! starts 10–180 px away (the `tune_thesis_scale` test replays the sweep):
//! 0.08 is the largest scale that never diverges for plant gains up to 1.2
//! (0.10 diverges at 1.2), with a median of 5 and a maximum of 12 iterations.
//! The high set then has roots about {0.55, −0.60} in y: fast with the visible
//! overshoot of Fig. 11; the low set about {0.70, −0.20}.
//!
//! The per-strategy presets ([`GainSchedule::for_strategy`]) are the tuned
//! gains the thesis proposes as future work (§9.2); see that function for the
//! tuning method.

use crate::error::{ServoError, ensure_finite};

/// Table 1 of the thesis scaled to `vgr`'s dimensionless gains (see the
/// module docs).
pub const THESIS_GAIN_SCALE: f64 = 0.08;

/// Proportional and derivative gains per controlled axis, in the order
/// `(u→x, v→y, w→z, θ→θ)`; dimensionless (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gains {
    /// Proportional gains `[x, y, z, θ]`.
    pub p: [f64; 4],
    /// Derivative gains `[x, y, z, θ]`, acting on `e − e_prev`.
    pub d: [f64; 4],
}

impl Gains {
    /// The same `kp` and `kd` on every axis.
    pub const fn uniform(kp: f64, kd: f64) -> Self {
        Self {
            p: [kp; 4],
            d: [kd; 4],
        }
    }

    /// Every gain multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            p: self.p.map(|g| g * factor),
            d: self.d.map(|g| g * factor),
        }
    }

    /// Checks that every gain is finite, `p ≥ 0`, `d ≥ 0`, and
    /// `p + 2d < 2.5` (well past that, no plant-gain error leaves the loop stable).
    pub fn validate(&self) -> Result<(), ServoError> {
        for axis in 0..4 {
            let p = ensure_finite("gain p", self.p[axis])?;
            let d = ensure_finite("gain d", self.d[axis])?;
            if p < 0.0 || d < 0.0 {
                return Err(ServoError::InvalidConfig {
                    name: "gains",
                    reason: format!("axis {axis}: gains must be non-negative, got p {p}, d {d}"),
                });
            }
            if p + 2.0 * d >= 2.5 {
                return Err(ServoError::InvalidConfig {
                    name: "gains",
                    reason: format!("axis {axis}: p + 2d = {} is unstable", p + 2.0 * d),
                });
            }
        }
        Ok(())
    }
}

/// Table 1, high gains as printed (thesis units).
pub const TABLE1_HIGH: Gains = Gains {
    p: [8.0, 10.0, 4.0, 2.0],
    d: [3.5, 3.5, 2.0, 1.0],
};

/// Table 1, low gains as printed (thesis units).
pub const TABLE1_LOW: Gains = Gains {
    p: [4.0, 5.0, 4.0, 2.0],
    d: [1.75, 1.75, 2.0, 1.0],
};

/// Two gain sets and where to switch between them (thesis §4.3): the high
/// set until the target lies within a square of half-width `switch_px`
/// around the desired image point, then the low set.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GainSchedule {
    /// Coarse phase gains.
    pub high: Gains,
    /// Fine phase gains.
    pub low: Gains,
    /// Half-width of the switching square in px, on `u` and `v`.
    ///
    /// The thesis' "15-pixel square": a start "within 10 pixels on all axes"
    /// bypasses the high gains (§8.1.2.2), so 15 is a half-width.
    pub switch_px: f64,
}

impl Default for GainSchedule {
    /// [`GainSchedule::thesis`].
    fn default() -> Self {
        Self::thesis()
    }
}

impl GainSchedule {
    /// Table 1 scaled by [`THESIS_GAIN_SCALE`], switching inside ±15 px.
    pub fn thesis() -> Self {
        Self {
            high: TABLE1_HIGH.scaled(THESIS_GAIN_SCALE),
            low: TABLE1_LOW.scaled(THESIS_GAIN_SCALE),
            switch_px: 15.0,
        }
    }

    /// Gains tuned for one strategy (the thesis' future-work item, §9.2).
    ///
    /// Tuning method: a grid search on the default simulated cell over
    /// `Kp_high, Kp_low ∈ {0.7, 0.8, 0.9, 1.0}` and `Kd_high ∈ {0, 0.1}`
    /// (the same on every axis), 30 seeded cup starts 110–210 mm above the
    /// cup and up to ±30 mm off centre, servoing to ±5 px with the derived
    /// Jacobian of the nominal camera; the setting with the fewest mean
    /// iterations and no failure wins, and the linear-plant tests check that
    /// it still converges for a ±20 % Jacobian gain error.
    ///
    /// Results (mean iterations, all converged): visual servoing 2.97 at
    /// (0.7, 0.7), 2.37 at (0.8, 0.8), **1.87 at (0.9, 1.0)**; `Kd = 0.1`
    /// never helped (on a position-commanded plant it only adds the
    /// alternating mode, see the module docs). Both hybrids were insensitive
    /// over the whole grid (look-and-move 1.50–1.57, neural 1.27–1.33: after
    /// the computed move the servo makes at most one step), so they take
    /// (0.9, 0.9): a margin below dead-beat for a less accurate computed move.
    /// With Table 1 scaled ([`GainSchedule::thesis`]) visual servoing needs
    /// about 9 iterations, as in the thesis.
    pub fn for_strategy(strategy: crate::Strategy) -> Self {
        match strategy {
            crate::Strategy::VisualServo => Self {
                high: Gains::uniform(0.9, 0.0),
                low: Gains::uniform(1.0, 0.0),
                switch_px: 15.0,
            },
            crate::Strategy::LookAndMoveHybrid | crate::Strategy::NeuralHybrid => Self {
                high: Gains::uniform(0.9, 0.0),
                low: Gains::uniform(0.9, 0.0),
                switch_px: 15.0,
            },
        }
    }

    /// True when the error `(e_u, e_v)` lies inside the switching square.
    pub fn is_fine(&self, e_u: f64, e_v: f64) -> bool {
        e_u.abs() <= self.switch_px && e_v.abs() <= self.switch_px
    }

    /// Checks both gain sets and the switch size.
    pub fn validate(&self) -> Result<(), ServoError> {
        self.high.validate()?;
        self.low.validate()?;
        let s = ensure_finite("switch_px", self.switch_px)?;
        if s < 0.0 {
            return Err(ServoError::InvalidConfig {
                name: "switch_px",
                reason: format!("must be non-negative, got {s}"),
            });
        }
        Ok(())
    }
}
