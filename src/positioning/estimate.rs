use image::GrayImage;
use vgr_kinematics::ImageState;
use vgr_vision::VisionError;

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
