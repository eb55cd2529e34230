//! A worked example of implementing [`Arm`] for a real device: an arm
//! controller driven by text lines over any byte stream (a serial port, a
//! TCP socket), the way the thesis drove its CRS C-500 over a serial line
//! (§8: a RAPL-3 client on the controller turned text commands into moves).
//!
//! # The protocol
//!
//! One ASCII command per line, one reply line per command:
//!
//! | command                    | reply                                         |
//! |----------------------------|-----------------------------------------------|
//! | `WHERE`                    | `POS <x> <y> <z> <theta>`                     |
//! | `MOVE <x> <y> <z> <theta>` | `OK` once the move has finished, or an error  |
//!
//! Positions in millimetres, `theta` in **degrees** (as controllers
//! usually speak; the driver converts). An error reply is
//! `ERR <CODE> <free text>` with `CODE` one of `RANGE` (outside the
//! workspace: nothing moved), `SYNTAX` (malformed command), `FAULT` (the
//! controller stopped). The driver maps these, and I/O failures, onto
//! [`ErrorKind`]: `RANGE` → `OutOfWorkspace`, `FAULT` → `Fault`, a read
//! timeout → `Timeout`, a closed stream → `Disconnected`, anything else →
//! `Other`.
//!
//! ```
//! use std::io::{Cursor, Read, Write};
//! use vgr_hal::{Arm, ErrorKind, Error as _, WorldPose};
//! use vgr_drivers::line::LineArm;
//!
//! /// A stand-in for a serial port: canned replies in, commands out.
//! struct Scripted { replies: Cursor<Vec<u8>>, sent: Vec<u8> }
//! impl Read for Scripted {
//!     fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> { self.replies.read(buf) }
//! }
//! impl Write for Scripted {
//!     fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> { self.sent.write(buf) }
//!     fn flush(&mut self) -> std::io::Result<()> { Ok(()) }
//! }
//!
//! let port = Scripted {
//!     replies: Cursor::new(b"OK\nERR RANGE z below table\nPOS 10 20 150 90\n".to_vec()),
//!     sent: Vec::new(),
//! };
//! let mut arm = LineArm::new(port);
//! arm.move_to(WorldPose::new(10.0, 20.0, 150.0, std::f64::consts::FRAC_PI_2))?;
//! let refused = arm.move_to(WorldPose::new(10.0, 20.0, -5.0, 0.0)).unwrap_err();
//! assert_eq!(refused.kind(), ErrorKind::OutOfWorkspace);
//! let pose = arm.pose()?;
//! assert!((pose.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
//! let sent = String::from_utf8(arm.into_inner().sent).unwrap();
//! assert!(sent.starts_with("MOVE 10.0000 20.0000 150.0000 90.000000\n"));
//! # Ok::<(), vgr_drivers::line::LineArmError>(())
//! ```

use std::io::{self, BufRead, BufReader, Read, Write};

use thiserror::Error;

use vgr_hal::{Arm, ErrorKind, ErrorType, WorldPose};

/// Longest reply line the driver accepts, bytes.
pub const MAX_LINE: u64 = 256;

/// What went wrong talking to a line-protocol arm.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LineArmError {
    /// The stream failed (a timeout shows up here with kind `TimedOut` or
    /// `WouldBlock`).
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
    /// The controller closed the stream.
    #[error("controller closed the connection")]
    Disconnected,
    /// The controller refused the command.
    #[error("controller refused ({code}): {message}")]
    Rejected {
        /// The error code of the reply (`RANGE`, `SYNTAX`, `FAULT`, ...).
        code: String,
        /// The reply's free text.
        message: String,
    },
    /// The reply did not follow the protocol.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// A target with a NaN or infinite coordinate; nothing was sent.
    #[error("target pose is not finite: {0:?}")]
    NotFinite(WorldPose),
}

impl vgr_hal::Error for LineArmError {
    fn kind(&self) -> ErrorKind {
        match self {
            LineArmError::Io(e) => match e.kind() {
                io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock => ErrorKind::Timeout,
                io::ErrorKind::BrokenPipe
                | io::ErrorKind::ConnectionReset
                | io::ErrorKind::ConnectionAborted
                | io::ErrorKind::NotConnected
                | io::ErrorKind::UnexpectedEof => ErrorKind::Disconnected,
                _ => ErrorKind::Other,
            },
            LineArmError::Disconnected => ErrorKind::Disconnected,
            LineArmError::Rejected { code, .. } => match code.as_str() {
                "RANGE" => ErrorKind::OutOfWorkspace,
                "FAULT" => ErrorKind::Fault,
                _ => ErrorKind::Other,
            },
            LineArmError::Protocol(_) | LineArmError::NotFinite(_) => ErrorKind::Other,
        }
    }
}

/// An [`Arm`] driven over a text line protocol on any `Read + Write`
/// stream. Set timeouts on the stream itself (e.g.
/// `TcpStream::set_read_timeout`); a read that times out becomes
/// [`ErrorKind::Timeout`].
///
/// After a timeout (or an I/O or protocol error) the controller may still
/// answer the abandoned command later, and that late reply would be read as
/// the answer to the next one: treat such errors as losing the link, stop
/// the arm and reconnect (or drain the stream) before commanding it again.
/// A [`LineArmError::Rejected`] reply leaves the link in step.
#[derive(Debug)]
pub struct LineArm<T: Read + Write> {
    stream: BufReader<T>,
    line: String,
}

impl<T: Read + Write> LineArm<T> {
    /// Drives the controller at the other end of `stream`.
    pub fn new(stream: T) -> Self {
        LineArm {
            stream: BufReader::new(stream),
            line: String::new(),
        }
    }

    /// Gives the stream back.
    pub fn into_inner(self) -> T {
        self.stream.into_inner()
    }

    /// Sends one command line and returns the reply line (without its
    /// newline), having turned `ERR` replies into [`LineArmError::Rejected`].
    /// A command containing a line break (which would send two commands and
    /// put the replies out of step) is refused with
    /// [`LineArmError::Protocol`] and nothing is sent.
    pub fn transact(&mut self, command: &str) -> Result<&str, LineArmError> {
        if command.contains(['\n', '\r']) {
            return Err(LineArmError::Protocol(format!(
                "command contains a line break: {command:?}"
            )));
        }
        let out = self.stream.get_mut();
        out.write_all(command.as_bytes())?;
        out.write_all(b"\n")?;
        out.flush()?;
        self.line.clear();
        let n = (&mut self.stream)
            .take(MAX_LINE)
            .read_line(&mut self.line)?;
        if n == 0 {
            return Err(LineArmError::Disconnected);
        }
        if !self.line.ends_with('\n') {
            if n as u64 >= MAX_LINE {
                // Drop the rest of the over-long line so the next command
                // reads its own reply, not this line's tail. A failure here
                // (a timeout mid-line) leaves the link out of step anyway.
                let _ = self.stream.skip_until(b'\n');
                return Err(LineArmError::Protocol(format!(
                    "reply longer than {MAX_LINE} bytes"
                )));
            }
            return Err(LineArmError::Disconnected);
        }
        let reply = self.line.trim_end();
        // `ERR` alone or `ERR <CODE> ...`; "ERRATIC" is no error reply.
        let err = if reply == "ERR" {
            Some("")
        } else {
            reply.strip_prefix("ERR ")
        };
        if let Some(rest) = err {
            let rest = rest.trim_start();
            let (code, message) = rest.split_once(' ').unwrap_or((rest, ""));
            if code.is_empty() {
                return Err(LineArmError::Protocol("ERR reply without a code".into()));
            }
            return Err(LineArmError::Rejected {
                code: code.to_string(),
                message: message.to_string(),
            });
        }
        Ok(reply)
    }
}

/// Formats a pose as the four protocol numbers (mm, degrees).
pub fn format_pose(p: &WorldPose) -> String {
    format!(
        "{:.4} {:.4} {:.4} {:.6}",
        p.x,
        p.y,
        p.z,
        p.theta.to_degrees()
    )
}

/// Parses the four protocol numbers (mm, degrees) into a pose.
pub fn parse_pose(text: &str) -> Result<WorldPose, LineArmError> {
    let mut values = [0.0f64; 4];
    let mut fields = text.split_ascii_whitespace();
    for v in values.iter_mut() {
        let field = fields
            .next()
            .ok_or_else(|| LineArmError::Protocol(format!("expected 4 numbers in {text:?}")))?;
        *v = field
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| LineArmError::Protocol(format!("not a finite number: {field:?}")))?;
    }
    if fields.next().is_some() {
        return Err(LineArmError::Protocol(format!(
            "more than 4 numbers in {text:?}"
        )));
    }
    Ok(WorldPose::new(
        values[0],
        values[1],
        values[2],
        values[3].to_radians(),
    ))
}

impl<T: Read + Write> ErrorType for LineArm<T> {
    type Error = LineArmError;
}

impl<T: Read + Write> Arm for LineArm<T> {
    fn pose(&mut self) -> Result<WorldPose, LineArmError> {
        let reply = self.transact("WHERE")?;
        let rest = reply
            .strip_prefix("POS ")
            .ok_or_else(|| LineArmError::Protocol(format!("expected POS, got {reply:?}")))?;
        parse_pose(rest)
    }

    fn move_to(&mut self, target: WorldPose) -> Result<(), LineArmError> {
        if !target.is_finite() {
            return Err(LineArmError::NotFinite(target));
        }
        let command = format!("MOVE {}", format_pose(&target));
        match self.transact(&command)? {
            "OK" => Ok(()),
            other => Err(LineArmError::Protocol(format!(
                "expected OK, got {other:?}"
            ))),
        }
    }
}
