//! Drivers for the [`vgr_hal`] traits: the pieces between the vgr cell and
//! real devices.
//!
//! * [`line::LineArm`]: an [`Arm`](vgr_hal::Arm) driven by text lines over
//!   any `Read + Write` (a serial port, a TCP socket), the way the thesis
//!   drove its CRS C-500 controller.
//! * `serial` (feature `serial`): opens a serial port at the thesis'
//!   9600 baud, 8N1, for a [`line::LineArm`].
//! * [`image_sequence::ImageSequence`]: a [`Camera`](vgr_hal::Camera) that
//!   serves the PNG files of a folder (or a list, or images in memory) in
//!   order, with sequence numbers and timestamps, ending or looping.
//! * `record` and `replay` (feature `mcap`): wrappers that log every device
//!   call to an MCAP file Foxglove opens, and devices that serve such a
//!   file back, checking each command against the recorded one.
//!
//! # The controller side of the line protocol
//!
//! The thesis ran a small RAPL-3 client program on the arm's controller that
//! read commands from the serial line and answered each one. To use
//! [`line::LineArm`] with your arm, write that program for your controller:
//!
//! 1. Read bytes up to a newline (`\n`; a `\r` before it is ignored). One
//!    line is one command; answer every command with exactly **one** line,
//!    in order, and never send anything unasked.
//! 2. `WHERE` → `POS <x> <y> <z> <theta>`: the tool point (the centre
//!    between the fingertips) in millimetres in the vgr world frame (`z` up,
//!    table top at 0) and θ in **degrees** about `z`. Convert from the
//!    controller's base frame and units here, not in the cell.
//! 3. `MOVE <x> <y> <z> <theta>` (same units) → `OK` when the move has
//!    **finished** (not when it starts: the cell takes its next picture
//!    right after). Check the target first: outside the workspace answer
//!    `ERR RANGE <text>` and do not move; a malformed line gets
//!    `ERR SYNTAX <text>`; a move that stopped (e-stop, servo error)
//!    `ERR FAULT <text>`.
//! 4. Keep replies under [`line::MAX_LINE`] bytes, in ASCII.
//! 5. For the tagged framing ([`line::Framing::Tagged`], recommended: it
//!    makes a late or duplicated reply harmless), a command arrives as
//!    `#<n> <command>`; answer `#<n> <reply>` with the same `#<n> ` in
//!    front. Nothing else changes.
//!
//! The driver maps the replies onto [`vgr_hal::ErrorKind`] (`RANGE` →
//! `OutOfWorkspace`, `FAULT` → `Fault`) and a silent controller onto
//! `Timeout` (each call has a deadline, [`line::Deadlines`]: answer a
//! `MOVE` within [`line::Deadlines::motion`], 30 s by default), so the cell
//! stops safely. `tests/line_arm.rs` has a complete
//! controller in about 60 lines (over a loopback TCP socket) and
//! `tests/serial_pty.rs` one over a pseudo-terminal at 9600 baud.
//!
//! # Plugging in a frame grabber (V4L2, GenICam)
//!
//! A camera driver is one trait method. vgr takes no dependency on a
//! grabber SDK (those need system libraries); in your own crate, wrap the
//! SDK's stream and hand back 8-bit gray frames. With the `v4l` crate, for
//! example, the implementation looks like this (not compiled here):
//!
//! ```ignore
//! use v4l::{buffer::Type, io::traits::CaptureStream, prelude::*};
//! use vgr_hal::{Camera, ErrorKind, ErrorType, Frame};
//!
//! struct V4l2Camera { stream: MmapStream<'static>, width: u32, height: u32 }
//!
//! #[derive(Debug, thiserror::Error)]
//! #[error("V4L2: {0}")]
//! struct V4l2Error(#[from] std::io::Error);
//!
//! impl vgr_hal::Error for V4l2Error {
//!     fn kind(&self) -> ErrorKind {
//!         match self.0.kind() {
//!             std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock => ErrorKind::Timeout,
//!             std::io::ErrorKind::NotFound | std::io::ErrorKind::BrokenPipe => ErrorKind::Disconnected,
//!             _ => ErrorKind::Other,
//!         }
//!     }
//! }
//!
//! impl ErrorType for V4l2Camera { type Error = V4l2Error; }
//!
//! impl Camera for V4l2Camera {
//!     fn capture(&mut self) -> Result<Frame, V4l2Error> {
//!         let (buf, meta) = self.stream.next()?;
//!         // Format GREY (Y8): one byte per pixel. For YUYV take every other byte.
//!         let image = image::GrayImage::from_raw(self.width, self.height, buf.to_vec())
//!             .ok_or_else(|| std::io::Error::other("short buffer"))?;
//!         Ok(Frame {
//!             image,
//!             sequence: u64::from(meta.sequence),
//!             timestamp: Some(std::time::Duration::new(
//!                 meta.timestamp.sec as u64,
//!                 meta.timestamp.usec as u32 * 1000,
//!             )),
//!         })
//!     }
//! }
//! ```
//!
//! A GenICam camera (through Aravis or a vendor SDK) has the same shape:
//! pop a buffer from the stream, copy its Mono8 payload into a `GrayImage`,
//! take the frame id as the sequence number and the buffer's timestamp, and
//! map a timeout of the stream onto [`vgr_hal::ErrorKind::Timeout`] so the
//! cell retries it as a dropped frame.

pub mod image_sequence;
pub mod line;
#[cfg(feature = "mcap")]
pub mod record;
#[cfg(feature = "mcap")]
pub mod replay;
#[cfg(feature = "serial")]
pub mod serial;

// The README's examples run as doctests, so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
