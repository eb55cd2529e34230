//! The parallel-jaw gripper as the planner sees it: all lengths in image pixels.

use crate::error::{GraspError, check_min, gripper_error};

/// A two-finger parallel-jaw gripper, measured in image pixels (the caller
/// converts millimetres to pixels at the grasp depth).
///
/// Each finger is modelled as a rectangle `finger_width` across the grasp axis
/// and `finger_depth` along it (the footprint a finger's tip casts on the
/// image), see [`crate::PlannerConfig::collision_tolerance`] for how it is
/// checked against the part.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gripper {
    /// Smallest graspable width (distance between the contacts), px.
    pub min_opening: f64,
    /// Full opening of the jaw, px: the widest part it can close on. The jaw
    /// opens fully before it descends (`vgr_hal::Gripper::open`).
    pub max_opening: f64,
    /// Finger size across the grasp axis, px.
    pub finger_width: f64,
    /// Finger size along the grasp axis, px.
    pub finger_depth: f64,
}

impl Gripper {
    /// A gripper with the given openings and finger footprint (px).
    pub fn new(min_opening: f64, max_opening: f64, finger_width: f64, finger_depth: f64) -> Self {
        Self {
            min_opening,
            max_opening,
            finger_width,
            finger_depth,
        }
    }

    /// A gripper measured in millimetres, seen at `px_per_mm` image pixels
    /// per millimetre (the camera's scale at the height of the grasp: for a
    /// pinhole camera, focal length in pixels over the distance to the part's
    /// top).
    ///
    /// # Errors
    /// [`GraspError::InvalidGripper`] for a scale that is not finite and
    /// positive, or a converted gripper that [`Gripper::validate`] refuses.
    ///
    /// ```
    /// use vgr_grasp::Gripper;
    /// // A 0–80 mm jaw with 12 × 8 mm finger pads, at 2.5 px/mm.
    /// let g = Gripper::from_mm(0.0, 80.0, 12.0, 8.0, 2.5)?;
    /// assert_eq!((g.max_opening, g.finger_width, g.finger_depth), (200.0, 30.0, 20.0));
    /// assert!(Gripper::from_mm(0.0, 80.0, 12.0, 8.0, f64::NAN).is_err());
    /// # Ok::<(), vgr_grasp::GraspError>(())
    /// ```
    pub fn from_mm(
        min_opening_mm: f64,
        max_opening_mm: f64,
        finger_width_mm: f64,
        finger_depth_mm: f64,
        px_per_mm: f64,
    ) -> Result<Self, GraspError> {
        if !(px_per_mm.is_finite() && px_per_mm > 0.0) {
            return Err(gripper_error(
                "px_per_mm",
                format!("must be finite and positive, got {px_per_mm}"),
            ));
        }
        let g = Self::new(
            min_opening_mm * px_per_mm,
            max_opening_mm * px_per_mm,
            finger_width_mm * px_per_mm,
            finger_depth_mm * px_per_mm,
        );
        g.validate()?;
        Ok(g)
    }

    /// Checks every field: finite, openings `0 <= min <= max`, `max > 0`,
    /// finger sizes at least one pixel.
    pub fn validate(&self) -> Result<(), GraspError> {
        check_min(self.min_opening, 0.0, "min_opening", gripper_error)?;
        check_min(self.max_opening, 1.0, "max_opening", gripper_error)?;
        if self.min_opening > self.max_opening {
            return Err(gripper_error(
                "min_opening",
                format!(
                    "{} exceeds max_opening {}",
                    self.min_opening, self.max_opening
                ),
            ));
        }
        check_min(self.finger_width, 1.0, "finger_width", gripper_error)?;
        check_min(self.finger_depth, 1.0, "finger_depth", gripper_error)?;
        // Bound the collision window so a wild value cannot make a plan crawl.
        for (field, value) in [
            ("max_opening", self.max_opening),
            ("finger_width", self.finger_width),
            ("finger_depth", self.finger_depth),
        ] {
            if value > MAX_GRIPPER_PX {
                return Err(gripper_error(
                    field,
                    format!("{value} exceeds {MAX_GRIPPER_PX} px"),
                ));
            }
        }
        Ok(())
    }
}

/// Largest gripper dimension accepted, px (far beyond any camera frame).
pub const MAX_GRIPPER_PX: f64 = 16384.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_each_bad_field_by_name() {
        let good = Gripper::new(5.0, 80.0, 10.0, 12.0);
        assert!(good.validate().is_ok());
        let cases = [
            (
                Gripper {
                    min_opening: -1.0,
                    ..good
                },
                "min_opening",
            ),
            (
                Gripper {
                    min_opening: 90.0,
                    ..good
                },
                "min_opening",
            ),
            (
                Gripper {
                    max_opening: f64::NAN,
                    ..good
                },
                "max_opening",
            ),
            (
                Gripper {
                    finger_width: 0.0,
                    ..good
                },
                "finger_width",
            ),
            (
                Gripper {
                    finger_depth: f64::INFINITY,
                    ..good
                },
                "finger_depth",
            ),
            (
                Gripper {
                    max_opening: 1e9,
                    ..good
                },
                "max_opening",
            ),
        ];
        for (g, name) in cases {
            match g.validate() {
                Err(GraspError::InvalidGripper { field, .. }) => assert_eq!(field, name, "{g:?}"),
                other => panic!("{g:?} gave {other:?}"),
            }
        }
    }
}
