//! The two-box training plan of §6.2 (Fig. 18): the cone of poses from which
//! the target is visible, approximated by a wide box high up and a narrow
//! tall box down to the desired height.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{KinematicsError, ensure_finite};
use vgr_types::WorldPose;

/// Millimetres per inch.
pub const MM_PER_INCH: f64 = 25.4;

/// An axis-aligned box of tool positions relative to the plan's base pose,
/// sampled `count` times uniformly.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SampleBox {
    /// Edge lengths along world x, y, z, mm.
    pub size: [f64; 3],
    /// Centre relative to the base pose, mm.
    pub center: [f64; 3],
    /// Number of samples drawn in the box.
    pub count: usize,
}

/// The neural calibration's training plan: `upper` (2 × 1.5 × 3 in, 2000
/// points) and `lower` (0.75 × 0.75 × 5 in, 1000 points), both in mm relative
/// to a base pose, the pose at the desired height over the target. The lower
/// box rises from the base; the upper box shares its top, so the two overlap
/// over the upper box's height around the centre line.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TwoBoxWorkspace {
    /// The wide box of likely starting poses.
    pub upper: SampleBox,
    /// The narrow box down to the desired height.
    pub lower: SampleBox,
    /// Seed of the sample positions.
    pub seed: u64,
}

impl Default for TwoBoxWorkspace {
    /// The thesis' plan with seed 0.
    fn default() -> Self {
        let lower_height = 5.0 * MM_PER_INCH;
        let upper_height = 3.0 * MM_PER_INCH;
        Self {
            upper: SampleBox {
                size: [2.0 * MM_PER_INCH, 1.5 * MM_PER_INCH, upper_height],
                center: [0.0, 0.0, lower_height - 0.5 * upper_height],
                count: 2000,
            },
            lower: SampleBox {
                size: [0.75 * MM_PER_INCH, 0.75 * MM_PER_INCH, lower_height],
                center: [0.0, 0.0, 0.5 * lower_height],
                count: 1000,
            },
            seed: 0,
        }
    }
}

impl TwoBoxWorkspace {
    /// The thesis' plan with the given seed.
    pub fn with_seed(seed: u64) -> Self {
        Self {
            seed,
            ..Self::default()
        }
    }

    /// Total number of poses [`TwoBoxWorkspace::sample`] returns.
    pub fn len(&self) -> usize {
        self.upper.count.saturating_add(self.lower.count)
    }

    /// True when both counts are zero.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The plan's tool poses around `base` (upper box first), all at the
    /// base heading. Same seed, same poses.
    ///
    /// ```
    /// use vgr_kinematics::{TwoBoxWorkspace, WorldPose};
    /// let poses = TwoBoxWorkspace::default().sample(&WorldPose::new(0.0, 0.0, 20.0, 0.0))?;
    /// assert_eq!(poses.len(), 3000);
    /// assert!(poses.iter().all(|p| p.z >= 20.0 && p.z <= 20.0 + 127.0));
    /// # Ok::<(), vgr_kinematics::KinematicsError>(())
    /// ```
    pub fn sample(&self, base: &WorldPose) -> Result<Vec<WorldPose>, KinematicsError> {
        if !base.is_finite() {
            return Err(KinematicsError::NotFinite {
                name: "base pose",
                value: f64::NAN,
            });
        }
        for (name, b) in [("upper", &self.upper), ("lower", &self.lower)] {
            for (&s, &c) in b.size.iter().zip(&b.center) {
                ensure_finite(name, s)?;
                ensure_finite(name, c)?;
                if s < 0.0 {
                    return Err(KinematicsError::InvalidParameter {
                        name: "box size",
                        reason: format!("{name} box has a negative edge {s}"),
                    });
                }
            }
        }
        const MAX_SAMPLES: usize = 10_000_000;
        if self.len() > MAX_SAMPLES {
            return Err(KinematicsError::InvalidParameter {
                name: "count",
                reason: format!("{} samples is more than {MAX_SAMPLES}", self.len()),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut poses = Vec::with_capacity(self.len());
        for b in [&self.upper, &self.lower] {
            for _ in 0..b.count {
                let p: [f64; 3] = std::array::from_fn(|i| {
                    let half = 0.5 * b.size[i];
                    b.center[i]
                        + if half > 0.0 {
                            rng.random_range(-half..=half)
                        } else {
                            0.0
                        }
                });
                let pose = WorldPose::new(base.x + p[0], base.y + p[1], base.z + p[2], base.theta);
                // Finite boxes near f64::MAX can still overflow the sum.
                if !pose.is_finite() {
                    return Err(KinematicsError::NotFinite {
                        name: "plan pose",
                        value: pose.x + pose.y + pose.z,
                    });
                }
                poses.push(pose);
            }
        }
        Ok(poses)
    }
}
