//! Replay (feature `mcap`): devices that serve a [recorded](crate::record)
//! run back, so the same code re-runs it without hardware.
//!
//! [`ReplayLog`] reads a recording; [`ReplayLog::devices`] hands out two
//! cameras, an arm and a gripper that answer every call with the recorded
//! answer, in the recorded order. Each call is checked against the recorded
//! one: the same device method, and for `move_to` the same target within
//! [`Tolerance`]. The first call that differs is the run's
//! [`Divergence`]; from then on every device call fails (kind
//! `Disconnected`), so the code under replay stops where it left the
//! recorded path.
//!
//! ```
//! use vgr_drivers::image_sequence::ImageSequence;
//! use vgr_drivers::record::{CameraRole, Recorded, Recorder};
//! use vgr_drivers::replay::{ReplayLog, Tolerance};
//! use vgr_hal::Camera;
//!
//! let recorder = Recorder::in_memory()?;
//! let images = vec![image::GrayImage::from_pixel(4, 3, image::Luma([7]))];
//! let mut camera = Recorded::camera(ImageSequence::from_images(images), &recorder, CameraRole::Eye);
//! let live = camera.capture()?;
//! let bytes = recorder.finish()?.bytes.expect("in memory");
//!
//! let log = ReplayLog::from_bytes(&bytes)?;
//! let mut replay = log.devices(Tolerance::default());
//! let again = replay.eye.capture()?;
//! assert_eq!(again.image, live.image);
//! assert_eq!(again.sequence, live.sequence);
//! assert!(replay.divergence().is_none());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use base64::Engine as _;
use image::GrayImage;
use thiserror::Error;
use vgr_hal::{Arm, Camera, ErrorKind, ErrorType, Frame, GripOutcome, Gripper, Opening, WorldPose};

use crate::record::{
    ArmCall, ArmMessage, CameraRole, CaptureMessage, ErrorMessage, GripperCall, GripperMessage,
    topics,
};

/// The topic whose messages mark the start of a cycle: `{"index": n, …}`
/// (vgr-cell's recorder writes it), so a divergence can name its cycle.
pub const CYCLE_TOPIC: &str = "/cell/cycle";

/// What went wrong reading a recording.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The bytes are not a readable MCAP file (truncated, corrupted).
    #[error("not a readable MCAP file: {0}")]
    Mcap(String),
    /// A message on a known topic does not decode.
    #[error("message {index} on {topic}: {reason}")]
    Message {
        /// The topic.
        topic: String,
        /// The message's position in the file, from 0.
        index: usize,
        /// Why.
        reason: String,
    },
}

/// One message of a topic the replay devices do not serve (the cell's
/// configuration, records, annotations, …).
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedMessage {
    /// Its log time, ns.
    pub log_time_ns: u64,
    /// Its bytes (JSON for vgr's topics).
    pub data: Vec<u8>,
}

/// What one recorded call answered.
#[derive(Debug, Clone)]
enum Answer {
    Capture(Result<Frame, ReplayedError>),
    ArmPose(Result<WorldPose, ReplayedError>),
    ArmMove {
        target: WorldPose,
        result: Result<(), ReplayedError>,
    },
    Gripper {
        call: GripperCall,
        /// The width `open_to()` asked for.
        width_mm: Option<f64>,
        /// `close()`'s holding width, or `open_to()`'s opening (`None`:
        /// empty, or fully open).
        result: Result<Option<f64>, ReplayedError>,
    },
}

/// One recorded device call.
#[derive(Debug, Clone)]
struct Call {
    answer: Answer,
    /// The cycle it belongs to (the last cycle marker before it).
    cycle: Option<u64>,
    log_time_ns: u64,
}

/// A recording, read into memory and checked.
#[derive(Debug, Clone, Default)]
pub struct ReplayLog {
    eye: VecDeque<Call>,
    side: VecDeque<Call>,
    arm: VecDeque<Call>,
    gripper: VecDeque<Call>,
    other: BTreeMap<String, Vec<LoggedMessage>>,
    /// The log time of the last message before the first device call.
    start_ns: u64,
}

impl ReplayLog {
    /// Reads the recording at `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReplayError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| ReplayError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes)
    }

    /// Reads a recording from its bytes. Any damage (a truncated file, a
    /// flipped byte the format notices, a message that does not decode) is
    /// a typed error.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ReplayError> {
        check_framing(bytes).map_err(ReplayError::Mcap)?;
        let stream =
            mcap::MessageStream::new(bytes).map_err(|e| ReplayError::Mcap(e.to_string()))?;
        let mut log = ReplayLog::default();
        let mut pending: [Option<GrayImage>; 2] = [None, None];
        let mut cycle = None;
        let mut seen_call = false;
        for (index, message) in stream.enumerate() {
            let message = message.map_err(|e| ReplayError::Mcap(e.to_string()))?;
            let topic = message.channel.topic.as_str();
            let bad = |reason: String| ReplayError::Message {
                topic: topic.to_string(),
                index,
                reason,
            };
            let json = || -> Result<serde_json::Value, ReplayError> {
                serde_json::from_slice(&message.data).map_err(|e| bad(e.to_string()))
            };
            let time = message.log_time;
            let call = |answer| Call {
                answer,
                cycle,
                log_time_ns: time,
            };
            match topic {
                topics::EYE_IMAGE | topics::SIDE_IMAGE => {
                    let slot = usize::from(topic == topics::SIDE_IMAGE);
                    pending[slot] = Some(decode_image(&json()?).map_err(bad)?);
                }
                topics::EYE_CAPTURE | topics::SIDE_CAPTURE => {
                    let role = if topic == topics::EYE_CAPTURE {
                        CameraRole::Eye
                    } else {
                        CameraRole::Side
                    };
                    let slot = usize::from(role == CameraRole::Side);
                    let capture: CaptureMessage =
                        serde_json::from_slice(&message.data).map_err(|e| bad(e.to_string()))?;
                    let result = match (capture.error, capture.sequence, pending[slot].take()) {
                        (Some(e), _, _) => Err(ReplayedError::Recorded {
                            kind: e.kind,
                            message: e.message,
                        }),
                        (None, Some(sequence), Some(image)) => Ok(Frame {
                            image,
                            sequence,
                            timestamp: capture.timestamp_ns.map(Duration::from_nanos),
                        }),
                        _ => return Err(bad("a delivered frame without its image".into())),
                    };
                    let queue = match role {
                        CameraRole::Eye => &mut log.eye,
                        CameraRole::Side => &mut log.side,
                    };
                    queue.push_back(call(Answer::Capture(result)));
                    seen_call = true;
                }
                topics::ARM_CALL => {
                    let m: ArmMessage =
                        serde_json::from_slice(&message.data).map_err(|e| bad(e.to_string()))?;
                    let recorded = |e: ErrorMessage| ReplayedError::Recorded {
                        kind: e.kind,
                        message: e.message,
                    };
                    let answer = match (m.call, m.error, m.pose) {
                        (ArmCall::Pose, Some(e), _) => Answer::ArmPose(Err(recorded(e))),
                        (ArmCall::Pose, None, Some(pose)) => Answer::ArmPose(Ok(pose)),
                        (ArmCall::Pose, None, None) => {
                            return Err(bad("a pose() answer without a pose".into()));
                        }
                        (ArmCall::MoveTo { target }, error, _) => Answer::ArmMove {
                            target,
                            result: error.map_or(Ok(()), |e| Err(recorded(e))),
                        },
                    };
                    log.arm.push_back(call(answer));
                    seen_call = true;
                }
                topics::GRIPPER_CALL => {
                    let m: GripperMessage =
                        serde_json::from_slice(&message.data).map_err(|e| bad(e.to_string()))?;
                    let result = match m.error {
                        Some(e) => Err(ReplayedError::Recorded {
                            kind: e.kind,
                            message: e.message,
                        }),
                        None if m.call == GripperCall::OpenTo => Ok(m.opened_mm),
                        None => Ok(m.holding_mm),
                    };
                    log.gripper.push_back(call(Answer::Gripper {
                        call: m.call,
                        width_mm: m.width_mm,
                        result,
                    }));
                    seen_call = true;
                }
                _ => {
                    if topic == CYCLE_TOPIC {
                        cycle = json()?.get("index").and_then(serde_json::Value::as_u64);
                    }
                    if !seen_call {
                        log.start_ns = time;
                    }
                    log.other
                        .entry(topic.to_string())
                        .or_default()
                        .push(LoggedMessage {
                            log_time_ns: time,
                            data: message.data.into_owned(),
                        });
                }
            }
        }
        Ok(log)
    }

    /// The messages of a topic the devices do not serve, in order (empty
    /// when the recording has none).
    pub fn messages(&self, topic: &str) -> &[LoggedMessage] {
        self.other.get(topic).map_or(&[], Vec::as_slice)
    }

    /// The topics other than the devices', with their message counts.
    pub fn other_topics(&self) -> impl Iterator<Item = (&str, usize)> {
        self.other.iter().map(|(t, m)| (t.as_str(), m.len()))
    }

    /// Recorded calls per device: eye captures, side captures, arm calls,
    /// gripper calls.
    pub fn call_counts(&self) -> [usize; 4] {
        [
            self.eye.len(),
            self.side.len(),
            self.arm.len(),
            self.gripper.len(),
        ]
    }

    /// Devices serving this recording from its start.
    pub fn devices(&self, tolerance: Tolerance) -> ReplayDevices {
        let state = Arc::new(Mutex::new(State {
            queues: [
                self.eye.clone(),
                self.side.clone(),
                self.arm.clone(),
                self.gripper.clone(),
            ],
            tolerance,
            divergence: None,
            clock_ns: self.start_ns,
        }));
        let shared = Shared(state);
        ReplayDevices {
            eye: ReplayCamera {
                shared: shared.clone(),
                role: CameraRole::Eye,
            },
            side: ReplayCamera {
                shared: shared.clone(),
                role: CameraRole::Side,
            },
            arm: ReplayArm {
                shared: shared.clone(),
            },
            gripper: ReplayGripper {
                shared: shared.clone(),
            },
            shared,
        }
    }
}

/// The MCAP magic, at both ends of a complete file.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// The chunk record's opcode.
const OP_CHUNK: u8 = 0x06;

/// Checks the record framing of a whole file before the `mcap` reader sees
/// it: both magics, every record inside the file, and every record of an
/// (uncompressed) chunk inside its chunk. mcap 0.24's reader panics on an
/// inner record that overruns its chunk (an overflowing subtraction), so a
/// damaged file must be refused here, with a typed error.
fn check_framing(bytes: &[u8]) -> Result<(), String> {
    let body = bytes
        .strip_prefix(MAGIC)
        .and_then(|b| b.strip_suffix(MAGIC))
        .ok_or("the magic is missing at the start or the end (a truncated file?)")?;
    walk_records(body, |op, record| {
        if op == OP_CHUNK {
            check_chunk(record)
        } else {
            Ok(())
        }
    })
}

/// Calls `each` on every `[opcode u8][length u64][body]` record of `bytes`,
/// which they must fill exactly.
fn walk_records(
    bytes: &[u8],
    mut each: impl FnMut(u8, &[u8]) -> Result<(), String>,
) -> Result<(), String> {
    let mut rest = bytes;
    while !rest.is_empty() {
        let (op, len, after) = record_header(rest)?;
        let body = after
            .get(..len)
            .ok_or_else(|| format!("record 0x{op:02x} of {len} bytes overruns its container"))?;
        each(op, body)?;
        rest = &after[len..];
    }
    Ok(())
}

fn record_header(bytes: &[u8]) -> Result<(u8, usize, &[u8]), String> {
    let (&op, rest) = bytes.split_first().ok_or("an empty record")?;
    let (len, rest) = take_u64(rest)?;
    let len = usize::try_from(len).map_err(|_| format!("record length {len} too large"))?;
    Ok((op, len, rest))
}

fn take_u64(bytes: &[u8]) -> Result<(u64, &[u8]), String> {
    let (head, rest) = bytes.split_at_checked(8).ok_or("a length cut short")?;
    let mut le = [0u8; 8];
    le.copy_from_slice(head);
    Ok((u64::from_le_bytes(le), rest))
}

/// A chunk: start and end time, uncompressed size, CRC, the compression
/// name, then its records' length and the records.
fn check_chunk(chunk: &[u8]) -> Result<(), String> {
    let rest = chunk.get(28..).ok_or("a chunk header cut short")?;
    let (name_len, rest) = rest.split_at_checked(4).ok_or("a chunk header cut short")?;
    let name_len =
        u32::from_le_bytes([name_len[0], name_len[1], name_len[2], name_len[3]]) as usize;
    let (compression, rest) = rest
        .split_at_checked(name_len)
        .ok_or("a chunk's compression name overruns it")?;
    if !compression.is_empty() {
        return Err(format!(
            "a compressed chunk ({}); vgr records without compression",
            String::from_utf8_lossy(compression)
        ));
    }
    let (records_len, rest) = take_u64(rest)?;
    let records = usize::try_from(records_len)
        .ok()
        .and_then(|n| rest.get(..n))
        .filter(|r| r.len() == rest.len())
        .ok_or("a chunk's records overrun it")?;
    walk_records(records, |_, _| Ok(()))
}

fn decode_image(message: &serde_json::Value) -> Result<GrayImage, String> {
    let data = message
        .get("data")
        .and_then(serde_json::Value::as_str)
        .ok_or("no data field")?;
    let png = base64::engine::general_purpose::STANDARD
        .decode(data)
        .map_err(|e| format!("data is not base64: {e}"))?;
    let image = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
        .map_err(|e| format!("data is not a PNG: {e}"))?;
    Ok(image.into_luma8())
}

/// How close a `move_to` target must be to the recorded one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Per coordinate, mm. Default 1e-6: the same code computes the same
    /// target to the last bits.
    pub mm: f64,
    /// For θ, rad. Default 1e-9.
    pub rad: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            mm: 1e-6,
            rad: 1e-9,
        }
    }
}

/// The first call that left the recorded path.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// The cycle the recorded call belonged to (`None` before the first
    /// cycle marker, or past the end of the recording).
    pub cycle: Option<u64>,
    /// The device: `eye camera`, `side camera`, `arm`, `gripper`.
    pub device: &'static str,
    /// The recorded call (`move_to(x, y, z, θ)`, `pose()`, `capture()`,
    /// `end of recording`, …).
    pub recorded: String,
    /// The call made now.
    pub now: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.cycle {
            Some(c) => write!(f, "cycle {c}, ")?,
            None => f.write_str("before any cycle, ")?,
        }
        write!(
            f,
            "{}: recorded {}, now {}",
            self.device, self.recorded, self.now
        )
    }
}

/// The error a replayed device returns.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ReplayedError {
    /// The recorded call failed, with this kind (so the code under replay
    /// takes the same branch).
    #[error("recorded {kind} error: {message}")]
    Recorded {
        /// The recorded kind.
        kind: ErrorKind,
        /// The recorded text.
        message: String,
    },
    /// The run has left the recorded path.
    #[error("replay diverged: {0}")]
    Diverged(Divergence),
}

impl vgr_hal::Error for ReplayedError {
    fn kind(&self) -> ErrorKind {
        match self {
            ReplayedError::Recorded { kind, .. } => *kind,
            ReplayedError::Diverged(_) => ErrorKind::Disconnected,
        }
    }
}

struct State {
    /// eye, side, arm, gripper.
    queues: [VecDeque<Call>; 4],
    tolerance: Tolerance,
    divergence: Option<Divergence>,
    clock_ns: u64,
}

#[derive(Clone)]
struct Shared(Arc<Mutex<State>>);

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Takes the next recorded call of `queue` if `matches` accepts it;
    /// otherwise records the divergence.
    fn next(
        &self,
        queue: usize,
        device: &'static str,
        now: String,
        matches: impl FnOnce(&Answer, &Tolerance) -> Result<(), String>,
    ) -> Result<Answer, ReplayedError> {
        let mut state = self.lock();
        if let Some(d) = &state.divergence {
            return Err(ReplayedError::Diverged(d.clone()));
        }
        let tolerance = state.tolerance;
        let verdict = match state.queues[queue].front() {
            None => Err((None, "end of recording".to_string())),
            Some(call) => matches(&call.answer, &tolerance).map_err(|r| (call.cycle, r)),
        };
        match verdict {
            Ok(()) => {
                let call = state.queues[queue].pop_front().ok_or_else(|| {
                    ReplayedError::Diverged(Divergence {
                        cycle: None,
                        device,
                        recorded: "end of recording".into(),
                        now: now.clone(),
                    })
                })?;
                state.clock_ns = call.log_time_ns;
                Ok(call.answer)
            }
            Err((cycle, recorded)) => {
                let d = Divergence {
                    cycle,
                    device,
                    recorded,
                    now,
                };
                state.divergence = Some(d.clone());
                Err(ReplayedError::Diverged(d))
            }
        }
    }
}

/// The replayed devices of one [`ReplayLog`], sharing its position.
pub struct ReplayDevices {
    /// The eye-in-hand camera.
    pub eye: ReplayCamera,
    /// The side camera.
    pub side: ReplayCamera,
    /// The arm.
    pub arm: ReplayArm,
    /// The gripper.
    pub gripper: ReplayGripper,
    shared: Shared,
}

impl std::fmt::Debug for ReplayDevices {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReplayDevices").finish_non_exhaustive()
    }
}

impl ReplayDevices {
    /// The first divergence, if the run has left the recorded path.
    pub fn divergence(&self) -> Option<Divergence> {
        self.probe().divergence()
    }

    /// Recorded calls not replayed yet, per device (eye, side, arm,
    /// gripper): all zero when a run replayed the whole recording.
    pub fn remaining(&self) -> [usize; 4] {
        self.probe().remaining()
    }

    /// A handle that reports the divergence and the remaining calls after
    /// the devices have been handed to the code under replay.
    pub fn probe(&self) -> ReplayProbe {
        ReplayProbe {
            shared: self.shared.clone(),
        }
    }

    /// A clock, in seconds, that reads the recorded log time of the last
    /// call replayed (before any, the time of the last message before the
    /// first call; [`ReplayProbe::set_time_ns`] sets it), so a replayed run
    /// measures the recorded cycle times. It converts as
    /// `Duration::as_secs_f64` does, so a recording made with a `Duration`
    /// clock gives the same seconds to the last bit.
    pub fn clock(&self) -> impl FnMut() -> f64 + Send + 'static {
        let shared = self.shared.clone();
        move || Duration::from_nanos(shared.lock().clock_ns).as_secs_f64()
    }
}

/// Watches a replay's position: see [`ReplayDevices::probe`].
#[derive(Clone)]
pub struct ReplayProbe {
    shared: Shared,
}

impl std::fmt::Debug for ReplayProbe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReplayProbe").finish_non_exhaustive()
    }
}

impl ReplayProbe {
    /// The first divergence, if the run has left the recorded path.
    pub fn divergence(&self) -> Option<Divergence> {
        self.shared.lock().divergence.clone()
    }

    /// Recorded calls not replayed yet, per device (eye, side, arm, gripper).
    pub fn remaining(&self) -> [usize; 4] {
        let state = self.shared.lock();
        [0, 1, 2, 3].map(|i| state.queues[i].len())
    }

    /// Sets the replay clock to `ns` (e.g. a cycle marker's log time at the
    /// start of a cycle run on another recorded clock).
    pub fn set_time_ns(&self, ns: u64) {
        self.shared.lock().clock_ns = ns;
    }
}

/// A camera serving recorded captures.
pub struct ReplayCamera {
    shared: Shared,
    role: CameraRole,
}

impl ErrorType for ReplayCamera {
    type Error = ReplayedError;
}

impl Camera for ReplayCamera {
    fn capture(&mut self) -> Result<Frame, ReplayedError> {
        let (queue, device) = match self.role {
            CameraRole::Eye => (0, "eye camera"),
            CameraRole::Side => (1, "side camera"),
        };
        match self
            .shared
            .next(queue, device, "capture()".into(), |_, _| Ok(()))?
        {
            Answer::Capture(result) => result,
            _ => unreachable_answer(device),
        }
    }
}

/// An arm serving recorded answers and checking each command.
pub struct ReplayArm {
    shared: Shared,
}

fn describe(call: &ArmCall) -> String {
    match call {
        ArmCall::Pose => "pose()".into(),
        ArmCall::MoveTo { target: t } => format!("move_to({}, {}, {}, {})", t.x, t.y, t.z, t.theta),
    }
}

/// The recorded arm call an answer belongs to, as a divergence names it.
fn describe_answer(answer: &Answer) -> String {
    match answer {
        Answer::ArmPose(_) => describe(&ArmCall::Pose),
        Answer::ArmMove { target, .. } => describe(&ArmCall::MoveTo { target: *target }),
        _ => "another device's call".into(),
    }
}

/// A queue holds only its own device's answers; reaching this is a bug in
/// [`ReplayLog::from_bytes`], reported as a divergence rather than a panic.
fn unreachable_answer<T>(device: &'static str) -> Result<T, ReplayedError> {
    Err(ReplayedError::Diverged(Divergence {
        cycle: None,
        device,
        recorded: "an answer of another device".into(),
        now: "this device's call".into(),
    }))
}

impl ErrorType for ReplayArm {
    type Error = ReplayedError;
}

impl Arm for ReplayArm {
    fn pose(&mut self) -> Result<WorldPose, ReplayedError> {
        let now = ArmCall::Pose;
        let answer = self.shared.next(2, "arm", describe(&now), |a, _| match a {
            Answer::ArmPose(_) => Ok(()),
            other => Err(describe_answer(other)),
        })?;
        match answer {
            Answer::ArmPose(result) => result,
            _ => unreachable_answer("arm"),
        }
    }

    fn move_to(&mut self, target: WorldPose) -> Result<(), ReplayedError> {
        let now = ArmCall::MoveTo { target };
        let answer = self
            .shared
            .next(2, "arm", describe(&now), |a, tol| match a {
                Answer::ArmMove { target: r, .. }
                    if (r.x - target.x).abs() <= tol.mm
                        && (r.y - target.y).abs() <= tol.mm
                        && (r.z - target.z).abs() <= tol.mm
                        && (r.theta - target.theta).abs() <= tol.rad =>
                {
                    Ok(())
                }
                other => Err(describe_answer(other)),
            })?;
        match answer {
            Answer::ArmMove { result, .. } => result,
            _ => unreachable_answer("arm"),
        }
    }
}

/// A gripper serving recorded answers.
pub struct ReplayGripper {
    shared: Shared,
}

impl ErrorType for ReplayGripper {
    type Error = ReplayedError;
}

impl ReplayGripper {
    /// Serves the next recorded gripper answer if it is `now`'s (for
    /// `open_to`, a width within the arm's tolerance in mm of `width_mm`).
    fn call(
        &mut self,
        now: GripperCall,
        width_mm: Option<f64>,
    ) -> Result<Option<f64>, ReplayedError> {
        let name = |c: GripperCall, w: Option<f64>| match (c, w) {
            (GripperCall::Open, _) => "open()".to_string(),
            (GripperCall::Close, _) => "close()".to_string(),
            (GripperCall::OpenTo, Some(w)) => format!("open_to({w:.3} mm)"),
            (GripperCall::OpenTo, None) => "open_to(?)".to_string(),
        };
        let same_width = |recorded: Option<f64>, tol: f64| match (recorded, width_mm) {
            (Some(r), Some(w)) => (r - w).abs() <= tol,
            (r, w) => r.is_none() && w.is_none(),
        };
        let answer = self
            .shared
            .next(3, "gripper", name(now, width_mm), |a, tol| match a {
                Answer::Gripper {
                    call, width_mm: w, ..
                } if *call == now && same_width(*w, tol.mm) => Ok(()),
                Answer::Gripper {
                    call, width_mm: w, ..
                } => Err(name(*call, *w)),
                _ => Err("another device's call".into()),
            })?;
        match answer {
            Answer::Gripper { result, .. } => result,
            _ => unreachable_answer("gripper"),
        }
    }
}

impl Gripper for ReplayGripper {
    fn open(&mut self) -> Result<(), ReplayedError> {
        self.call(GripperCall::Open, None).map(|_| ())
    }

    fn close(&mut self) -> Result<GripOutcome, ReplayedError> {
        Ok(match self.call(GripperCall::Close, None)? {
            Some(width_mm) => GripOutcome::Holding { width_mm },
            None => GripOutcome::Empty,
        })
    }

    fn open_to(&mut self, width_mm: f64) -> Result<Opening, ReplayedError> {
        Ok(match self.call(GripperCall::OpenTo, Some(width_mm))? {
            Some(width_mm) => Opening::Width { width_mm },
            None => Opening::Full,
        })
    }
}
