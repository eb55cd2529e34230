//! The PD law of thesis §4.2 (Fig. 10) with the gain schedule of §4.3.

use nalgebra::Vector4;
use vgr_kinematics::{ImageState, WorldOffset};

use crate::config::{ServoConfig, limit_offset};
use crate::error::{ServoError, ensure_finite};
use crate::gains::GainSchedule;
use crate::jacobian::FeatureJacobian;

/// Where the positioner is in its sequence (thesis Fig. 11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Phase {
    /// The single computed-kinematics (look-and-move) move.
    LookAndMove,
    /// Servoing with the high gains, outside the switching square.
    Coarse,
    /// Servoing with the low gains, inside the switching square.
    Fine,
    /// Within tolerance on every controlled axis.
    Converged,
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Phase::LookAndMove => "look-and-move",
            Phase::Coarse => "coarse",
            Phase::Fine => "fine",
            Phase::Converged => "converged",
        })
    }
}

/// The image-feature error `e = s − s*`: px on `u`, `v`, `w`, rad on θ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FeatureError {
    /// px.
    pub u: f64,
    /// px.
    pub v: f64,
    /// px.
    pub w: f64,
    /// rad, folded into `[−π/2, π/2)` (a blob's orientation is defined modulo π).
    pub theta: f64,
}

impl FeatureError {
    /// `measured − desired`, θ folded modulo π.
    pub fn between(measured: &ImageState, desired: &ImageState) -> Self {
        Self {
            u: measured.u - desired.u,
            v: measured.v - desired.v,
            w: measured.w - desired.w,
            theta: fold_half_turn(measured.theta - desired.theta),
        }
    }

    /// RMS of the pixel errors `(u, v, w)`: the thesis' error measure (§8.1.2.1).
    pub fn rms_px(&self) -> f64 {
        ((self.u * self.u + self.v * self.v + self.w * self.w) / 3.0).sqrt()
    }

    /// Largest absolute pixel error over `(u, v, w)`.
    pub fn max_abs_px(&self) -> f64 {
        self.u.abs().max(self.v.abs()).max(self.w.abs())
    }

    /// The components `(u, v, w, θ)` as a vector.
    pub fn to_vector(&self) -> Vector4<f64> {
        Vector4::new(self.u, self.v, self.w, self.theta)
    }
}

/// Folds an angle into `[−π/2, π/2)`.
fn fold_half_turn(angle: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let folded = (angle + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;
    // rem_euclid can return a value that rounds to π itself (θ just below
    // −π/2), which lands on +π/2, outside the half-open range.
    if folded >= FRAC_PI_2 {
        folded - PI
    } else {
        folded
    }
}

/// What one PD step decided.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ServoCommand {
    /// The tool motion to command, world mm and rad (zero when converged).
    pub offset: WorldOffset,
    /// [`Phase::Coarse`], [`Phase::Fine`] or [`Phase::Converged`].
    pub phase: Phase,
    /// The error this command answers.
    pub error: FeatureError,
    /// True when the error was within tolerance (no motion needed).
    pub converged: bool,
    /// True when the offset was shortened to the per-step limit.
    pub limited: bool,
}

/// The PD image-based visual servo: `Δpose = −J⁻¹(s)·(Kp·e + Kd·(e − e_prev))`.
///
/// `J = ∂s/∂pose`, so moving by `−J⁻¹·e` cancels the error on a linear plant;
/// the gains are dimensionless (see [`crate::gains`]). The derivative term is
/// zero on the first step after construction or [`PdServo::reset`] (no
/// derivative kick). State: only the previous error.
///
/// ```
/// use nalgebra::Matrix4;
/// use vgr_kinematics::ImageState;
/// use vgr_servo::{ConstantJacobian, GainSchedule, PdServo, Phase, ServoConfig};
///
/// // 2 px per mm in u and v, 1.5 px per mm in w, θ one to one; image u along −x.
/// let j = Matrix4::from_diagonal(&nalgebra::Vector4::new(-2.0, 2.0, 1.5, 1.0));
/// let jacobian = ConstantJacobian::from_interaction(&j)?;
/// let mut servo = PdServo::new(jacobian, GainSchedule::thesis(), ServoConfig::default())?;
/// let desired = ImageState::new(320.0, 240.0, 155.0, 0.0);
/// let command = servo.step(&ImageState::new(380.0, 240.0, 155.0, 0.0), &desired)?;
/// assert_eq!(command.phase, Phase::Coarse);
/// assert!(command.offset.dx > 0.0); // u too large: move along +x
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct PdServo<J> {
    jacobian: J,
    gains: GainSchedule,
    config: ServoConfig,
    previous: Option<Vector4<f64>>,
    heading: f64,
}

impl<J: FeatureJacobian> PdServo<J> {
    /// A servo over `jacobian`; fails on invalid gains or configuration.
    pub fn new(jacobian: J, gains: GainSchedule, config: ServoConfig) -> Result<Self, ServoError> {
        gains.validate()?;
        config.validate()?;
        Ok(Self {
            jacobian,
            gains,
            config,
            previous: None,
            heading: 0.0,
        })
    }

    /// Sets the tool heading (rad) the Jacobian is evaluated at; the
    /// positioner sets it from the arm's pose before every step. A
    /// non-finite value is ignored (the previous heading stays).
    pub fn set_heading(&mut self, tool_theta: f64) {
        if tool_theta.is_finite() {
            self.heading = tool_theta;
        }
    }

    /// The tool heading the Jacobian is evaluated at, rad.
    pub fn heading(&self) -> f64 {
        self.heading
    }

    /// The gain schedule in use.
    pub fn gains(&self) -> &GainSchedule {
        &self.gains
    }

    /// The configuration in use.
    pub fn config(&self) -> &ServoConfig {
        &self.config
    }

    /// The Jacobian model.
    pub fn jacobian(&self) -> &J {
        &self.jacobian
    }

    /// Forgets the previous error (call after a move the servo did not
    /// command, such as the computed-kinematics move).
    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// True when `error` is within tolerance on every controlled axis.
    pub fn within_tolerance(&self, error: &FeatureError) -> bool {
        let tol = self.config.tolerance_px;
        let pixels = error.u.abs() <= tol && error.v.abs() <= tol && error.w.abs() <= tol;
        pixels && (!self.config.control_theta || error.theta.abs() <= self.config.tolerance_rad)
    }

    /// One PD step from the `measured` image state towards `desired`.
    ///
    /// Errors: a non-finite feature (`NotFinite`), or a Jacobian that cannot
    /// be evaluated at `measured` (`Kinematics`). Nothing changes on error.
    pub fn step(
        &mut self,
        measured: &ImageState,
        desired: &ImageState,
    ) -> Result<ServoCommand, ServoError> {
        check_state("measured", measured)?;
        check_state("desired", desired)?;
        let error = FeatureError::between(measured, desired);
        if self.within_tolerance(&error) {
            self.previous = Some(self.controlled(&error));
            return Ok(ServoCommand {
                offset: WorldOffset::default(),
                phase: Phase::Converged,
                error,
                converged: true,
                limited: false,
            });
        }
        let fine = self.gains.is_fine(error.u, error.v);
        let (phase, gains) = if fine {
            (Phase::Fine, &self.gains.low)
        } else {
            (Phase::Coarse, &self.gains.high)
        };
        let e = self.controlled(&error);
        let de = self.previous.map_or_else(Vector4::zeros, |p| e - p);
        let drive = Vector4::from_fn(|i, _| gains.p[i] * e[i] + gains.d[i] * de[i]);
        let inverse = self.jacobian.inverse_jacobian(measured, self.heading)?;
        let mut motion = -(inverse * drive);
        if !self.config.control_theta {
            motion[3] = 0.0;
        }
        if motion.iter().any(|m| !m.is_finite()) {
            return Err(ServoError::NotFinite {
                name: "commanded offset",
                value: f64::NAN,
            });
        }
        let (offset, limited) = limit_offset(
            WorldOffset::from_vector(&motion),
            self.config.max_step_mm,
            self.config.max_step_rad,
        );
        self.previous = Some(e);
        Ok(ServoCommand {
            offset,
            phase,
            error,
            converged: false,
            limited,
        })
    }

    /// The error vector the law acts on: θ zeroed unless controlled.
    fn controlled(&self, error: &FeatureError) -> Vector4<f64> {
        let mut e = error.to_vector();
        if !self.config.control_theta {
            e[3] = 0.0;
        }
        e
    }
}

/// `Err(NotFinite)` naming the first non-finite component of `s`.
pub(crate) fn check_state(which: &'static str, s: &ImageState) -> Result<(), ServoError> {
    let names: [&'static str; 4] = match which {
        "measured" => ["measured u", "measured v", "measured w", "measured theta"],
        _ => ["desired u", "desired v", "desired w", "desired theta"],
    };
    for (name, value) in names.into_iter().zip([s.u, s.v, s.w, s.theta]) {
        ensure_finite(name, value)?;
    }
    Ok(())
}
