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
//!
//! # Implementing the traits for your hardware
//!
//! 1. **An error type** that says what went wrong in your driver's terms,
//!    and implements [`Error`] by mapping each case onto an [`ErrorKind`]:
//!    a frame grabber that did not deliver → `Timeout`; a serial port or
//!    socket that closed → `Disconnected`; the controller's "position out
//!    of range" → `OutOfWorkspace` (and the arm must not have moved); an
//!    emergency stop or servo error → `Fault`.
//! 2. **[`ErrorType`]** on your device, naming that error.
//! 3. **The trait itself.** Conventions every vgr crate relies on:
//!    * [`Arm`] poses are the tool point (the centre between the
//!      fingertips) in world millimetres with `z` up and the table top at
//!      `z = 0`, θ in radians about world `z` (see `vgr-kinematics`).
//!      Convert from your controller's units and base frame in the driver.
//!      `move_to` returns when the move has *finished*; `pose` returns what
//!      the controller believes (encoders), not a measurement.
//!    * [`Camera::capture`] returns a *new* frame each call, 8-bit gray,
//!      with a sequence number that grows with every frame the device
//!      produced (so a gap shows a dropped frame) and, when the device has a
//!      clock, a timestamp.
//!    * [`Gripper::open`] opens fully and releases; [`Gripper::close`]
//!      reports [`GripOutcome::Holding`] with the jaw separation when the
//!      jaws stopped on something, [`GripOutcome::Empty`] when they closed
//!      fully. [`Gripper::open_to`] pre-shapes the jaws to a width before a
//!      grasp, so the fingers come down nearer the part; a gripper that
//!      cannot leaves it out, and the default opens fully and says so
//!      ([`Opening::Full`]).
//!
//! **A camera** over a hypothetical frame-grabber SDK looks like this:
//!
//! ```
//! use std::time::Duration;
//! use image::GrayImage;
//! use vgr_hal::{Camera, ErrorKind, ErrorType, Frame};
//!
//! #[derive(Debug, thiserror::Error)]
//! enum GrabberError {
//!     #[error("no frame within {0:?}")]
//!     NoFrame(Duration),
//!     #[error("board unplugged")]
//!     Gone,
//! }
//!
//! impl vgr_hal::Error for GrabberError {
//!     fn kind(&self) -> ErrorKind {
//!         match self {
//!             GrabberError::NoFrame(_) => ErrorKind::Timeout,
//!             GrabberError::Gone => ErrorKind::Disconnected,
//!         }
//!     }
//! }
//!
//! /// Stands in for the vendor's handle.
//! struct Grabber { frames: u64 }
//!
//! impl ErrorType for Grabber {
//!     type Error = GrabberError;
//! }
//!
//! impl Camera for Grabber {
//!     fn capture(&mut self) -> Result<Frame, GrabberError> {
//!         // A real driver waits on the board here and copies its buffer.
//!         self.frames += 1;
//!         Ok(Frame {
//!             image: GrayImage::new(640, 480),
//!             sequence: self.frames,
//!             timestamp: Some(Duration::from_millis(33 * self.frames)),
//!         })
//!     }
//! }
//!
//! let mut camera = Grabber { frames: 0 };
//! let first = camera.capture()?;
//! let second = camera.capture()?;
//! assert!(second.sequence > first.sequence);
//! # Ok::<(), GrabberError>(())
//! ```
//!
//! **An arm**: `vgr-drivers` has the complete worked example, a driver
//! (`vgr_drivers::line::LineArm`) for a controller that speaks text lines
//! over any `Read + Write` (a serial port, a TCP socket), with its protocol,
//! what the program on the controller must answer, the mapping of its
//! replies onto [`ErrorKind`], and tests against controller threads over a
//! loopback socket and over a pseudo-terminal at 9600 baud. Start from it
//! when your controller takes text commands; for a vendor SDK keep its
//! shape (refuse non-finite targets before sending, convert units at the
//! boundary, map every failure to a kind).
//!
//! **A gripper**: a parallel-jaw gripper usually has a close command and a
//! jaw-width reading; `close` reports what the width says.
//!
//! ```
//! use vgr_hal::{ErrorKind, ErrorType, GripOutcome, Gripper, Opening};
//!
//! #[derive(Debug, thiserror::Error)]
//! #[error("gripper did not finish within its timeout")]
//! struct Stalled;
//!
//! impl vgr_hal::Error for Stalled {
//!     fn kind(&self) -> ErrorKind {
//!         ErrorKind::Timeout
//!     }
//! }
//!
//! /// Stands in for a gripper on a digital output with a width encoder.
//! struct Jaws { width_mm: f64, part_mm: Option<f64> }
//!
//! /// Fully closed jaws read this wide, mm.
//! const CLOSED_MM: f64 = 2.0;
//! /// Fully open jaws read this wide, mm.
//! const OPEN_MM: f64 = 90.0;
//!
//! impl ErrorType for Jaws {
//!     type Error = Stalled;
//! }
//!
//! impl Gripper for Jaws {
//!     fn open(&mut self) -> Result<(), Stalled> {
//!         // Real driver: set the output, wait for the width to settle.
//!         self.width_mm = OPEN_MM;
//!         Ok(())
//!     }
//!     fn close(&mut self) -> Result<GripOutcome, Stalled> {
//!         // Real driver: set the output, wait, read the encoder.
//!         self.width_mm = self.part_mm.unwrap_or(CLOSED_MM);
//!         Ok(if self.width_mm > CLOSED_MM + 0.5 {
//!             GripOutcome::Holding { width_mm: self.width_mm }
//!         } else {
//!             GripOutcome::Empty
//!         })
//!     }
//!     // Only for a gripper with a position command (a servo-driven jaw);
//!     // leave it out and the default opens fully.
//!     fn open_to(&mut self, width_mm: f64) -> Result<Opening, Stalled> {
//!         // Real driver: refuse NaN with your own error before sending.
//!         self.width_mm = width_mm.clamp(CLOSED_MM, OPEN_MM);
//!         Ok(Opening::Width { width_mm: self.width_mm })
//!     }
//! }
//!
//! let mut jaws = Jaws { width_mm: OPEN_MM, part_mm: Some(70.0) };
//! assert_eq!(jaws.open_to(80.0)?, Opening::Width { width_mm: 80.0 });
//! assert_eq!(jaws.close()?, GripOutcome::Holding { width_mm: 70.0 });
//! jaws.open()?;
//! jaws.part_mm = None;
//! assert_eq!(jaws.close()?, GripOutcome::Empty);
//! # Ok::<(), Stalled>(())
//! ```
//!
//! # Handing the devices to vgr
//!
//! The sorting cell of `vgr-cell` is generic over one
//! [`Camera`] looking down from the tool (eye-in-hand), a second
//! [`Camera`] fixed beside the work area looking along world `+x` (it
//! measures the gripper-to-part gap `w`), an [`Arm`] and a [`Gripper`]; it
//! takes them by value, so pass `&mut device` (blanket impls below) to keep
//! using them afterwards, or `Box<dyn Camera<Error = E>>` to choose at run
//! time. `vgr-sim` implements all four for the simulated cell, which is
//! what every vgr example and test runs on.

use std::time::Duration;

use image::GrayImage;
pub use vgr_types::WorldPose;

/// The kind of a hardware error, shared by every device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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

/// How far [`Gripper::open_to`] opened the jaws.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Opening {
    /// Fully, as [`Gripper::open`] does: the gripper cannot pre-shape.
    Full,
    /// To this jaw separation, mm (the width asked for, within the gripper's
    /// range).
    Width {
        /// Jaw separation, mm.
        width_mm: f64,
    },
}

/// A parallel-jaw gripper.
pub trait Gripper: ErrorType {
    /// Opens the jaws fully (to the gripper's maximum opening) and releases
    /// whatever they hold.
    fn open(&mut self) -> Result<(), Self::Error>;
    /// Closes the jaws and reports what they hold.
    fn close(&mut self) -> Result<GripOutcome, Self::Error>;
    /// Opens the jaws to `width_mm` apart (pre-shaping, before a grasp) and
    /// releases whatever they hold; reports how far they opened. A width
    /// outside the gripper's range opens to the nearest end of it; one that
    /// is not finite is refused with an error.
    ///
    /// The default opens fully ([`Gripper::open`]) and reports
    /// [`Opening::Full`], so a gripper that cannot pre-shape need not
    /// implement it; a caller that planned for a narrower opening then knows
    /// not to come down with the jaws wide open.
    fn open_to(&mut self, width_mm: f64) -> Result<Opening, Self::Error> {
        let _ = width_mm;
        self.open().map(|()| Opening::Full)
    }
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
    fn open_to(&mut self, width_mm: f64) -> Result<Opening, Self::Error> {
        (**self).open_to(width_mm)
    }
}

impl<T: Gripper + ?Sized> Gripper for Box<T> {
    fn open(&mut self) -> Result<(), Self::Error> {
        (**self).open()
    }
    fn close(&mut self) -> Result<GripOutcome, Self::Error> {
        (**self).close()
    }
    fn open_to(&mut self, width_mm: f64) -> Result<Opening, Self::Error> {
        (**self).open_to(width_mm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An arm that remembers its last target.
    struct Recorder(WorldPose);

    impl ErrorType for Recorder {
        type Error = std::convert::Infallible;
    }

    impl Arm for Recorder {
        fn pose(&mut self) -> Result<WorldPose, Self::Error> {
            Ok(self.0)
        }
        fn move_to(&mut self, target: WorldPose) -> Result<(), Self::Error> {
            self.0 = target;
            Ok(())
        }
    }

    fn drive<A: Arm>(mut arm: A, to: WorldPose) -> WorldPose {
        arm.move_to(to).ok();
        arm.pose().unwrap_or_default()
    }

    #[test]
    fn blanket_impls_forward_to_the_device() {
        let mut arm = Recorder(WorldPose::default());
        let p = WorldPose::new(1.0, 2.0, 3.0, 0.5);
        assert_eq!(drive(&mut arm, p), p);
        // The lender keeps the device and sees the move.
        assert_eq!(arm.0, p);
        let q = WorldPose::new(4.0, 5.0, 6.0, -0.5);
        let boxed: Box<dyn Arm<Error = std::convert::Infallible>> = Box::new(arm);
        assert_eq!(drive(boxed, q), q);
    }

    /// Jaws with only `open` and `close`, counting the opens.
    struct OpenClose {
        opens: u32,
    }

    impl ErrorType for OpenClose {
        type Error = std::convert::Infallible;
    }

    impl Gripper for OpenClose {
        fn open(&mut self) -> Result<(), Self::Error> {
            self.opens += 1;
            Ok(())
        }
        fn close(&mut self) -> Result<GripOutcome, Self::Error> {
            Ok(GripOutcome::Empty)
        }
    }

    /// Jaws that pre-shape, within 5..=90 mm.
    struct Shaping(f64);

    impl ErrorType for Shaping {
        type Error = std::convert::Infallible;
    }

    impl Gripper for Shaping {
        fn open(&mut self) -> Result<(), Self::Error> {
            self.0 = 90.0;
            Ok(())
        }
        fn close(&mut self) -> Result<GripOutcome, Self::Error> {
            Ok(GripOutcome::Empty)
        }
        fn open_to(&mut self, width_mm: f64) -> Result<Opening, Self::Error> {
            self.0 = width_mm.clamp(5.0, 90.0);
            Ok(Opening::Width { width_mm: self.0 })
        }
    }

    fn open_lent<G: Gripper>(mut gripper: G, width_mm: f64) -> Result<Opening, G::Error> {
        gripper.open_to(width_mm)
    }

    #[test]
    fn a_gripper_that_cannot_pre_shape_opens_fully_and_says_so() {
        let mut jaws = OpenClose { opens: 0 };
        assert_eq!(jaws.open_to(30.0), Ok(Opening::Full));
        assert_eq!(jaws.opens, 1);
        // Through the blanket impls too.
        assert_eq!(open_lent(&mut jaws, 30.0), Ok(Opening::Full));
        assert_eq!(jaws.opens, 2);
    }

    #[test]
    fn the_blanket_impls_forward_a_pre_shaping_open() {
        let mut jaws = Shaping(0.0);
        assert_eq!(
            open_lent(&mut jaws, 40.0),
            Ok(Opening::Width { width_mm: 40.0 })
        );
        assert_eq!(jaws.0, 40.0);
        let mut boxed: Box<dyn Gripper<Error = std::convert::Infallible>> = Box::new(jaws);
        assert_eq!(boxed.open_to(200.0), Ok(Opening::Width { width_mm: 90.0 }));
    }

    #[test]
    fn grip_outcome_and_kind_display() {
        assert!(GripOutcome::Holding { width_mm: 3.0 }.is_holding());
        assert!(!GripOutcome::Empty.is_holding());
        assert_eq!(ErrorKind::OutOfWorkspace.to_string(), "out of workspace");
    }
}

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
