use image::GrayImage;
use vgr_kinematics::ImageState;
use vgr_vision::{SideGapConfig, TargetConfig, VisionError, find_target, measure_side_gap};

/// Turns one eye-in-hand frame and one side-camera frame into the image
/// state the positioner regulates.
pub trait StateEstimator {
    /// The image state, or why it could not be measured (no target, a
    /// clipped gripper, an unusable image).
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError>;
}

impl<T: StateEstimator + ?Sized> StateEstimator for &T {
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError> {
        (**self).estimate(eye, side)
    }
}

/// The vgr-vision estimator: `(u, v)` the target centroid found by
/// [`find_target`] in the eye-in-hand frame, `w` the side-camera gap of
/// [`measure_side_gap`], θ the target's inertial angle.
///
/// θ is turned into the kinematics convention (counter-clockwise as
/// displayed): vision measures from +x toward +y, so `θ = −orientation`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VisionEstimator {
    /// How the eye-in-hand target is found.
    pub eye: TargetConfig,
    /// How the side-camera gap is measured.
    pub side: SideGapConfig,
}

impl Default for VisionEstimator {
    /// vgr-vision's defaults, except the size filter's upper bound: the
    /// thesis' 20 000 px suits its lens, but the default simulated cup fills
    /// about 40 000 px at the grasping height (w = 155 px), so up to 150 000 px
    /// (half the 640×480 frame) is accepted.
    fn default() -> Self {
        let mut eye = TargetConfig::default();
        eye.filter.max_area = 150_000;
        Self {
            eye,
            side: SideGapConfig::default(),
        }
    }
}

impl StateEstimator for VisionEstimator {
    fn estimate(&self, eye: &GrayImage, side: &GrayImage) -> Result<ImageState, VisionError> {
        let target = find_target(eye, &self.eye)?;
        let gap = measure_side_gap(side, &self.side)?;
        let (u, v) = target.blob.centroid;
        Ok(ImageState::new(u, v, gap.w, -target.blob.orientation))
    }
}
