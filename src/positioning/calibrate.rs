//! The calibration routine: find the reference pose by servoing, then move
//! the arm through sample offsets around it and record what the cameras see
//! (thesis §4.1 grid, §6.2 two-box set).

use vgr_hal::{Arm, Camera, WorldPose};
use vgr_kinematics::{ImageState, WorldOffset};
use vgr_servo::ServoConfig;

use super::rig::Rig;
use super::run::Positioner;
use crate::error::Error;

/// One recorded sample: where the arm was, what was seen, and the move that
/// takes the tool from there back to the reference pose (the answer a
/// computed-kinematics model must give for `state`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationSample {
    /// The arm's reported pose.
    pub pose: WorldPose,
    /// The image state measured there.
    pub state: ImageState,
    /// `pose → reference` offset.
    pub to_reference: WorldOffset,
}

/// Where the reference is and what was recorded around it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationRecording {
    /// The pose at which the target shows the desired state.
    pub reference_pose: WorldPose,
    /// The state measured there (mean of several frames).
    pub reference_state: ImageState,
    /// One sample per offset where the target was found.
    pub samples: Vec<CalibrationSample>,
    /// Offsets where the target could not be measured.
    pub skipped: usize,
}

/// The regular grid of offsets of the linear calibration (§4.1): `n` values
/// per axis, evenly spaced over `±half_extent` mm around the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GridSpec {
    /// Half-extent `(x, y, z)`, mm.
    pub half_extent: [f64; 3],
    /// Points per axis `(x, y, z)` (at least 1; 1 means only the centre).
    pub points: [usize; 3],
}

impl Default for GridSpec {
    /// ±40 mm in x and y, ±60 mm in z, 7 × 7 × 5 points.
    fn default() -> Self {
        Self {
            half_extent: [40.0, 40.0, 60.0],
            points: [7, 7, 5],
        }
    }
}

impl GridSpec {
    /// The offsets, x fastest.
    pub fn offsets(&self) -> Result<Vec<WorldOffset>, Error> {
        let mut axes = Vec::with_capacity(3);
        for axis in 0..3 {
            let (h, n) = (self.half_extent[axis], self.points[axis]);
            if !h.is_finite() || h < 0.0 || n == 0 || n > 1000 {
                return Err(Error::InvalidInput {
                    name: "calibration grid",
                    reason: format!("axis {axis}: half-extent {h}, {n} points"),
                });
            }
            let values: Vec<f64> = if n == 1 {
                vec![0.0]
            } else {
                (0..n)
                    .map(|i| -h + 2.0 * h * i as f64 / (n - 1) as f64)
                    .collect()
            };
            axes.push(values);
        }
        let mut out = Vec::with_capacity(axes.iter().map(Vec::len).product());
        for &z in &axes[2] {
            for &y in &axes[1] {
                for &x in &axes[0] {
                    out.push(WorldOffset::new(x, y, z, 0.0));
                }
            }
        }
        Ok(out)
    }
}

/// How the routine finds the reference pose.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferenceSearch {
    /// Servo tolerance for the reference, px (tighter than a grasp run's).
    pub tolerance_px: f64,
    /// Servo iterations allowed.
    pub max_iterations: usize,
    /// Frames averaged for the reference state.
    pub frames: usize,
}

impl Default for ReferenceSearch {
    fn default() -> Self {
        Self {
            tolerance_px: 1.0,
            max_iterations: 40,
            frames: 5,
        }
    }
}

/// Servoes `positioner` (its strategy is ignored: pure visual servoing) onto
/// `desired` with the tighter tolerance of `search`, then measures the
/// reference state. Returns the reference pose and state.
pub fn find_reference<E: Camera, S: Camera, A: Arm>(
    positioner: &Positioner,
    rig: &mut Rig<E, S, A>,
    desired: &ImageState,
    search: &ReferenceSearch,
) -> Result<(WorldPose, ImageState), Error> {
    let config = ServoConfig {
        tolerance_px: search.tolerance_px,
        max_iterations: search.max_iterations,
        // Noise near a 1 px tolerance makes the RMS wander: do not call that divergence.
        diverging_after: search.max_iterations,
        ..positioner.config
    };
    let servo = positioner
        .clone()
        .with_strategy(vgr_servo::Strategy::VisualServo)
        .with_config(config);
    let run = servo.run(rig, desired)?.require_converged()?;
    let pose = run.final_pose;
    let frames = search.frames.max(1);
    let mut sum = nalgebra::Vector4::zeros();
    let mut count = 0usize;
    for _ in 0..frames {
        let (_, _, state) = positioner.measure(rig)?;
        if let Ok(state) = state {
            sum += state.to_vector();
            count += 1;
        }
    }
    if count == 0 {
        return Err(Error::Positioning(vgr_servo::Outcome::TargetLost {
            iterations: run.iterations(),
        }));
    }
    Ok((pose, ImageState::from_vector(&(sum / count as f64))))
}

/// Moves the arm to `reference + offset` for every offset, measures, and
/// returns to the reference. Offsets where the target is not found are
/// skipped and counted; poses outside the positioner's envelope are skipped
/// without moving.
pub fn record_samples<E: Camera, S: Camera, A: Arm>(
    positioner: &Positioner,
    rig: &mut Rig<E, S, A>,
    reference_pose: WorldPose,
    reference_state: ImageState,
    offsets: &[WorldOffset],
) -> Result<CalibrationRecording, Error> {
    let mut samples = Vec::with_capacity(offsets.len());
    let mut skipped = 0;
    for offset in offsets {
        let target = reference_pose + *offset;
        if !offset.is_finite() || !positioner.config.envelope.contains(&target) {
            skipped += 1;
            continue;
        }
        rig.move_to(target)?;
        let pose = rig.pose()?;
        match positioner.measure(rig)?.2 {
            Ok(state) => samples.push(CalibrationSample {
                pose,
                state,
                to_reference: pose.offset_to(&reference_pose),
            }),
            Err(_) => skipped += 1,
        }
    }
    rig.move_to(reference_pose)?;
    Ok(CalibrationRecording {
        reference_pose,
        reference_state,
        samples,
        skipped,
    })
}
