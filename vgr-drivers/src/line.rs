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
//! [`ErrorKind`]: `RANGE` → `OutOfWorkspace`, `FAULT` → `Fault`, a call
//! past its deadline → `Timeout`, a closed stream → `Disconnected`,
//! anything else → `Other`.
//!
//! # Deadlines
//!
//! Every call ends within its deadline ([`Deadlines`]: 2 s for `WHERE`,
//! 30 s for a `MOVE`, which is answered only when the arm has stopped) plus
//! at most one read timeout of the stream. The stream's own read timeout is
//! only the polling period: a read that times out is retried until the
//! call's deadline, so a slow move is not mistaken for a dead link, and a
//! controller that streams bytes without ever finishing a line cannot hold
//! a call longer than its deadline. **Set a read timeout on the stream**
//! (`TcpStream::set_read_timeout`; the `serial` module sets one): on a
//! blocking stream without one, a silent controller blocks the read itself,
//! which no deadline can interrupt.
//!
//! # Staying in step
//!
//! A reply must be matched to its command: a late or duplicated reply read
//! as the answer to the next command would report a refused move as done.
//! The driver defends against this in two framings:
//!
//! * [`Framing::Plain`] (the thesis' protocol, the default): bytes that
//!   have already arrived when a command is about to be sent were sent
//!   unasked, and are discarded (counted in [`LineArm::stale_lines`]).
//!   After a call that ended without its reply (a deadline, an I/O error),
//!   the next call first waits for the line to fall quiet (one read timeout
//!   without data) and discards what came. A late reply that arrives after
//!   that cannot be told from the real one: plain framing cannot be made
//!   safe against a controller that answers much later than the deadline.
//! * [`Framing::Tagged`] (recommended): each command goes out as
//!   `#<n> <command>` with a sequence number `n` that increases by one per
//!   command, and the controller echoes `#<n> ` in front of its reply. A
//!   reply with an older number is stale and skipped, whenever it arrives.
//!
//! ```
//! use std::collections::VecDeque;
//! use std::io::{Read, Write};
//! use vgr_hal::{Arm, ErrorKind, Error as _, WorldPose};
//! use vgr_drivers::line::LineArm;
//!
//! /// A stand-in for a serial port: answers each command line it is sent
//! /// with the next canned reply.
//! struct Scripted { replies: VecDeque<&'static str>, ready: VecDeque<u8>, sent: Vec<u8> }
//! impl Read for Scripted {
//!     fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> { self.ready.read(buf) }
//! }
//! impl Write for Scripted {
//!     fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
//!         for &b in buf.iter().filter(|&&b| b == b'\n') {
//!             let reply = self.replies.pop_front().unwrap_or_default();
//!             self.ready.extend(reply.bytes().chain([b]));
//!         }
//!         self.sent.write(buf)
//!     }
//!     fn flush(&mut self) -> std::io::Result<()> { Ok(()) }
//! }
//!
//! let port = Scripted {
//!     replies: ["OK", "ERR RANGE z below table", "POS 10 20 150 90"].into(),
//!     ready: VecDeque::new(),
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

use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use thiserror::Error;

use vgr_hal::{Arm, ErrorKind, ErrorType, WorldPose};

/// Longest reply line the driver accepts, bytes, its line end included.
pub const MAX_LINE: usize = 256;

/// What went wrong talking to a line-protocol arm.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LineArmError {
    /// The stream failed.
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
    /// The call did not get its reply line within its deadline.
    #[error("no reply to {command:?} within {limit:?}")]
    Deadline {
        /// The command (without a sequence tag).
        command: String,
        /// The deadline that passed.
        limit: Duration,
    },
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
            LineArmError::Deadline { .. } => ErrorKind::Timeout,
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

/// How long a call may wait for its reply line.
///
/// A call ends within its deadline plus at most one read timeout of the
/// stream (see the [module docs](self#deadlines)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Deadlines {
    /// For `WHERE` and for [`LineArm::transact`]. Default 2 s.
    pub query: Duration,
    /// For `MOVE`, answered when the arm has stopped: longer than the
    /// slowest move. Default 30 s.
    pub motion: Duration,
}

impl Default for Deadlines {
    fn default() -> Self {
        Deadlines {
            query: Duration::from_secs(2),
            motion: Duration::from_secs(30),
        }
    }
}

/// How replies are matched to commands (see the
/// [module docs](self#staying-in-step)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Framing {
    /// Bare command lines, as the thesis' controller spoke.
    #[default]
    Plain,
    /// `#<n> <command>`, answered `#<n> <reply>`: stale replies are
    /// recognised by their number.
    Tagged,
}

/// An [`Arm`] driven over a text line protocol on any `Read + Write`
/// stream. Set a read timeout on the stream itself (e.g.
/// `TcpStream::set_read_timeout`); calls are bounded by [`Deadlines`].
#[derive(Debug)]
pub struct LineArm<T: Read + Write> {
    stream: T,
    framing: Framing,
    deadlines: Deadlines,
    /// Bytes received and not yet consumed as a reply line.
    received: Vec<u8>,
    /// The current reply line is longer than [`MAX_LINE`]: its bytes are
    /// being dropped up to its line end.
    discarding: bool,
    /// A call ended without reading its reply: the reply may still come.
    out_of_step: bool,
    /// The sequence number of the last tagged command.
    sequence: u64,
    stale_lines: u64,
    reply: String,
}

impl<T: Read + Write> LineArm<T> {
    /// Drives the controller at the other end of `stream` with
    /// [`Framing::Plain`] and the default [`Deadlines`].
    pub fn new(stream: T) -> Self {
        LineArm {
            stream,
            framing: Framing::Plain,
            deadlines: Deadlines::default(),
            received: Vec::new(),
            discarding: false,
            out_of_step: false,
            sequence: 0,
            stale_lines: 0,
            reply: String::new(),
        }
    }

    /// Sets how replies are matched to commands.
    pub fn with_framing(mut self, framing: Framing) -> Self {
        self.framing = framing;
        self
    }

    /// Sets the deadlines of the calls.
    pub fn with_deadlines(mut self, deadlines: Deadlines) -> Self {
        self.deadlines = deadlines;
        self
    }

    /// Reply lines discarded so far as stale: sent unasked, or answering
    /// an earlier command.
    pub fn stale_lines(&self) -> u64 {
        self.stale_lines
    }

    /// Gives the stream back.
    pub fn into_inner(self) -> T {
        self.stream
    }

    /// Sends one command line and returns its reply line (without its line
    /// end or tag), having turned `ERR` replies into
    /// [`LineArmError::Rejected`]; waits at most [`Deadlines::query`].
    ///
    /// A command containing a line break (which would send two commands
    /// and put the replies out of step) is refused with
    /// [`LineArmError::Protocol`] and nothing is sent.
    pub fn transact(&mut self, command: &str) -> Result<&str, LineArmError> {
        self.transact_within(command, self.deadlines.query)
    }

    fn transact_within(&mut self, command: &str, limit: Duration) -> Result<&str, LineArmError> {
        if command.contains(['\n', '\r']) {
            return Err(LineArmError::Protocol(format!(
                "command contains a line break: {command:?}"
            )));
        }
        let deadline = Instant::now() + limit;
        let missed = |m: Missed| m.into_error(command, limit);
        // A line still being dropped from an earlier call is stale.
        let mut stale_tail = self.discarding;
        if self.framing == Framing::Plain {
            if self.out_of_step {
                self.wait_until_quiet(deadline).map_err(missed)?;
            }
            self.discard_received();
            stale_tail = false;
        }
        let line = match self.framing {
            Framing::Plain => format!("{command}\n"),
            Framing::Tagged => {
                self.sequence += 1;
                format!("#{} {command}\n", self.sequence)
            }
        };
        self.stream.write_all(line.as_bytes())?;
        self.stream.flush()?;
        let reply = loop {
            let line = match self.read_line(deadline) {
                Err(Missed::TooLong) if std::mem::take(&mut stale_tail) => {
                    self.stale_lines += 1;
                    continue;
                }
                other => other.map_err(missed)?,
            };
            stale_tail = false;
            match self.framing {
                Framing::Plain => break line,
                Framing::Tagged => match split_tag(&line) {
                    Some((n, rest)) if n == self.sequence => break rest.to_string(),
                    Some((n, _)) if n < self.sequence => self.stale_lines += 1,
                    _ => {
                        return Err(LineArmError::Protocol(format!(
                            "expected a reply tagged #{}, got {line:?}",
                            self.sequence
                        )));
                    }
                },
            }
        };
        self.reply = reply;
        let reply = self.reply.trim_end();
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

    /// Drops the bytes received but not asked for, counting their lines.
    fn discard_received(&mut self) {
        if !self.received.is_empty() || self.discarding {
            let lines = self.received.iter().filter(|&&b| b == b'\n').count();
            self.stale_lines += lines.max(1) as u64;
            self.received.clear();
            self.discarding = false;
        }
    }

    /// Reads and drops whatever the controller sends until a read times
    /// out with nothing received.
    fn wait_until_quiet(&mut self, deadline: Instant) -> Result<(), Missed> {
        let mut chunk = [0u8; 64];
        loop {
            if Instant::now() >= deadline {
                return Err(Missed::Deadline);
            }
            match self.stream.read(&mut chunk) {
                Ok(0) => return Err(Missed::Error(LineArmError::Disconnected)),
                Ok(n) => self.received.extend_from_slice(&chunk[..n]),
                Err(e) if is_timeout(&e) => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(Missed::Error(e.into())),
            }
        }
        self.discard_received();
        self.out_of_step = false;
        Ok(())
    }

    /// Reads one line (without its line end) by `deadline`, dropping an
    /// over-long line whole so the link stays in step.
    fn read_line(&mut self, deadline: Instant) -> Result<String, Missed> {
        let mut chunk = [0u8; 64];
        loop {
            if let Some(end) = self.received.iter().position(|&b| b == b'\n') {
                let line: Vec<u8> = self.received.drain(..=end).collect();
                if std::mem::take(&mut self.discarding) || line.len() > MAX_LINE {
                    return Err(Missed::TooLong);
                }
                let text = &line[..end];
                let text = text.strip_suffix(b"\r").unwrap_or(text);
                return String::from_utf8(text.to_vec()).map_err(|_| {
                    Missed::Error(LineArmError::Protocol(format!(
                        "reply is not UTF-8: {:?}",
                        String::from_utf8_lossy(text)
                    )))
                });
            }
            if self.received.len() >= MAX_LINE {
                self.received.clear();
                self.discarding = true;
            }
            if Instant::now() >= deadline {
                self.out_of_step = true;
                return Err(Missed::Deadline);
            }
            match self.stream.read(&mut chunk) {
                Ok(0) => {
                    self.out_of_step = true;
                    return Err(Missed::Error(LineArmError::Disconnected));
                }
                Ok(n) => self.received.extend_from_slice(&chunk[..n]),
                Err(e) if is_timeout(&e) || e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    self.out_of_step = true;
                    return Err(Missed::Error(e.into()));
                }
            }
        }
    }
}

/// Why a read ended without a line.
enum Missed {
    /// The call's deadline passed.
    Deadline,
    /// The line was longer than [`MAX_LINE`]; it was dropped whole.
    TooLong,
    Error(LineArmError),
}

impl Missed {
    fn into_error(self, command: &str, limit: Duration) -> LineArmError {
        match self {
            Missed::Deadline => LineArmError::Deadline {
                command: command.to_string(),
                limit,
            },
            Missed::TooLong => {
                LineArmError::Protocol(format!("reply longer than {MAX_LINE} bytes"))
            }
            Missed::Error(e) => e,
        }
    }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
    )
}

/// Splits `#<n> <reply>` into `n` and the reply.
fn split_tag(line: &str) -> Option<(u64, &str)> {
    let rest = line.strip_prefix('#')?;
    let (number, reply) = rest.split_once(' ').unwrap_or((rest, ""));
    Some((number.parse().ok()?, reply))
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
        let reply = self.transact_within("WHERE", self.deadlines.query)?;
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
        match self.transact_within(&command, self.deadlines.motion)? {
            "OK" => Ok(()),
            other => Err(LineArmError::Protocol(format!(
                "expected OK, got {other:?}"
            ))),
        }
    }
}
