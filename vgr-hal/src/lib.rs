//! Hardware abstraction for vgr: the few small traits a user implements to
//! run the vgr cell on a real camera, arm and gripper.
//!
//! Modelled on `embedded-hal` 1.0: every trait takes `&mut self`, has an
//! associated error type through [`ErrorType`], and that error reports a
//! shared [`ErrorKind`] so generic code can react (retry a [`ErrorKind::Timeout`],
//! stop on a [`ErrorKind::Fault`]) without knowing the device.
//!
//! Blanket implementations for `&mut T` and `Box<T>` let a caller lend a
//! device to the cell loop and keep it afterwards.

use std::time::Duration;

use image::GrayImage;
pub use vgr_kinematics::WorldPose;

/// The kind of a hardware error, shared by every device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The device did not answer in time (a dropped frame, a silent controller).
    Timeout,
    /// The link to the device is gone.
    Disconnected,
    /// A commanded pose lies outside the arm's workspace; nothing moved.
    OutOfWorkspace,
    /// The device reported a fault (an arm that stopped, a jammed gripper).
    Fault,
    /// Anything else.
    Other,
}

impl std::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ErrorKind::Timeout => "timeout",
            ErrorKind::Disconnected => "disconnected",
            ErrorKind::OutOfWorkspace => "out of workspace",
            ErrorKind::Fault => "fault",
            ErrorKind::Other => "other",
        })
    }
}

/// A device error: any error type that can say its [`ErrorKind`].
pub trait Error: std::error::Error + Send + Sync + 'static {
    /// The kind of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for std::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

/// Declares the error type of a device.
pub trait ErrorType {
    /// The device's error.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}

impl<T: ErrorType + ?Sized> ErrorType for Box<T> {
    type Error = T::Error;
}

/// One captured image.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The grayscale image.
    pub image: GrayImage,
    /// Increases by at least one with every new frame, so a caller can tell a
    /// stale frame from a new one.
    pub sequence: u64,
    /// Capture time on the device's clock, when it has one.
    pub timestamp: Option<Duration>,
}

/// A camera that delivers grayscale frames.
pub trait Camera: ErrorType {
    /// Captures a new frame. Blocks until it arrives or the device times out.
    fn capture(&mut self) -> Result<Frame, Self::Error>;
}

/// A 4-DOF arm (x, y, z, θ) moving its tool point in world coordinates.
pub trait Arm: ErrorType {
    /// The tool pose the arm reports now.
    fn pose(&mut self) -> Result<WorldPose, Self::Error>;
    /// Moves the tool to `target` and returns when the move has finished.
    /// A pose outside the workspace is refused with
    /// [`ErrorKind::OutOfWorkspace`] and the arm does not move.
    fn move_to(&mut self, target: WorldPose) -> Result<(), Self::Error>;
}

/// What closing the gripper achieved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GripOutcome {
    /// The jaws stopped on a part `width_mm` apart.
    Holding {
        /// Jaw separation when they stopped, mm.
        width_mm: f64,
    },
    /// The jaws closed on nothing (or the part slipped out).
    Empty,
}

impl GripOutcome {
    /// True when the gripper holds a part.
    pub fn is_holding(&self) -> bool {
        matches!(self, GripOutcome::Holding { .. })
    }
}

/// A parallel-jaw gripper.
pub trait Gripper: ErrorType {
    /// Opens the jaws fully (to the gripper's maximum opening) and releases
    /// whatever they hold.
    fn open(&mut self) -> Result<(), Self::Error>;
    /// Closes the jaws and reports what they hold.
    fn close(&mut self) -> Result<GripOutcome, Self::Error>;
}

impl<T: Camera + ?Sized> Camera for &mut T {
    fn capture(&mut self) -> Result<Frame, Self::Error> {
        (**self).capture()
    }
}

impl<T: Camera + ?Sized> Camera for Box<T> {
    fn capture(&mut self) -> Result<Frame, Self::Error> {
        (**self).capture()
    }
}

impl<T: Arm + ?Sized> Arm for &mut T {
    fn pose(&mut self) -> Result<WorldPose, Self::Error> {
        (**self).pose()
    }
    fn move_to(&mut self, target: WorldPose) -> Result<(), Self::Error> {
        (**self).move_to(target)
    }
}

impl<T: Arm + ?Sized> Arm for Box<T> {
    fn pose(&mut self) -> Result<WorldPose, Self::Error> {
        (**self).pose()
    }
    fn move_to(&mut self, target: WorldPose) -> Result<(), Self::Error> {
        (**self).move_to(target)
    }
}

impl<T: Gripper + ?Sized> Gripper for &mut T {
    fn open(&mut self) -> Result<(), Self::Error> {
        (**self).open()
    }
    fn close(&mut self) -> Result<GripOutcome, Self::Error> {
        (**self).close()
    }
}

impl<T: Gripper + ?Sized> Gripper for Box<T> {
    fn open(&mut self) -> Result<(), Self::Error> {
        (**self).open()
    }
    fn close(&mut self) -> Result<GripOutcome, Self::Error> {
        (**self).close()
    }
}
