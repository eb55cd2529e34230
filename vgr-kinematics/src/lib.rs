//! Geometry for a 4-DOF (x, y, z, θ) eye-in-hand arm: world poses, image
//! states, the pinhole camera model, the interaction matrix and its inverse,
//! and the two computed-kinematics calibrations of the thesis (§4.1 linear,
//! §6.2 neural).
//!
//! # Frames and units (every vgr crate uses these)
//!
//! * **World**: right-handed, millimetres, `z` up, the table top at `z = 0`.
//!   A [`WorldPose`] is the arm's tool point (the centre between the fingertips)
//!   and `theta` its rotation about world `z`, in radians, counter-clockwise
//!   seen from above.
//! * **Eye-in-hand camera**: rigidly mounted on the tool, looking down. With
//!   `theta = 0` and no mount error, image `u` (right) runs along world `+x`
//!   and image `v` (down) along world `−y`; the camera frame is the tool frame
//!   turned by π about `x` (camera `z` points down, into the scene).
//! * **Image**: pixels, origin at the top-left pixel's centre, `u` right, `v`
//!   down. An [`ImageState`] is `(u, v)` the target centroid in the eye-in-hand
//!   image, `w` the vertical pixel distance in the side camera between the
//!   gripper's lowest point and the part's top, and `theta` the target's
//!   orientation in the eye-in-hand image (radians), measured
//!   counter-clockwise as the image is displayed (`atan2(−Δv, Δu)`): it
//!   equals the target's world angle minus the camera heading, so it turns
//!   by `−dθ` when the tool turns by `dθ`. (A moment angle computed as
//!   `½·atan2(2μ11, μ20 − μ02)` in `v`-down pixel coordinates, such as
//!   `vgr_vision::Blob::orientation`, is its negative: convert with
//!   [`ImageState::theta_from_pixel_angle`].)
//! * **Side camera**: fixed, looking along world `+x`; its image rows grow
//!   towards world `−z`.
//!
//! # Contents
//!
//! * [`interaction_matrix`], [`inverse_jacobian`] with the controller's
//!   nominal [`ServoGeometry`] (§4.2; the derivation is in their docs).
//! * [`LinearCalibration`] (§4.1) and [`NeuralCalibration`] (§6.2), both
//!   [`ComputedKinematics`], fitted from [`CalibrationSample`]s recorded on a
//!   plan such as [`TwoBoxWorkspace`].
//! * [`point_image_state`]: the image state an ideal point target produces,
//!   for tests without rendering.

mod calibration;
mod camera;
mod error;
mod jacobian;
mod linear;
mod neural;
mod side_camera;
mod synthetic;
mod two_box;

pub use calibration::CalibrationSample;
pub use camera::{CameraMount, PinholeCamera};
pub use error::KinematicsError;
pub use jacobian::{MIN_DETERMINANT, ServoGeometry, interaction_matrix, inverse_jacobian};
pub use linear::{DepthPolynomial, LinearCalibration};
pub use neural::{InputDomain, NeuralCalibration, NeuralConfig};
pub use side_camera::SideCamera;
pub use synthetic::point_image_state;
pub use two_box::{MM_PER_INCH, SampleBox, TwoBoxWorkspace};
pub use vgr_nn::{TrainConfig, TrainReport};
pub use vgr_types::{ImageState, WorldOffset, WorldPose};

/// Computed kinematics: the single open-loop move of the hybrid positioner.
///
/// Given where the target appears ([`ImageState`]), say where it is relative
/// to the tool, as the world motion that would bring the tool onto it.
pub trait ComputedKinematics {
    /// The world offset from the current tool pose to the pose at which the
    /// target would be seen at the desired image state.
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError>;
}

impl<T: ComputedKinematics + ?Sized> ComputedKinematics for &T {
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError> {
        (**self).target_offset(s)
    }
}

impl<T: ComputedKinematics + ?Sized> ComputedKinematics for Box<T> {
    fn target_offset(&self, s: &ImageState) -> Result<WorldOffset, KinematicsError> {
        (**self).target_offset(s)
    }
}

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
