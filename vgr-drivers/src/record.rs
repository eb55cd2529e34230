//! Recording (feature `mcap`): every device call of a run, with its
//! timestamp, into one [MCAP](https://mcap.dev) file that the robotics
//! viewers open, and that [`replay`](crate::replay) serves back.
//!
//! Wrap each device in a [`Recorded`] sharing one [`Recorder`]; the
//! wrappers behave exactly like the devices and log every call:
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/eye/image`, `/side/image` | `foxglove.CompressedImage` (PNG) | every frame delivered |
//! | `/eye/capture`, `/side/capture` | `vgr.Capture` | every capture: sequence and timestamp, or the error |
//! | `/arm/call` | `vgr.ArmCall` | every `pose()` and `move_to()`: the target, the pose or the error |
//! | `/arm/tool` | `foxglove.FrameTransform` | the tool frame in `world` (m), after every successful call |
//! | `/gripper/call` | `vgr.GripperCall` | every `open()`, `close()` and `open_to()`: the outcome or the error |
//!
//! Messages are JSON (`message_encoding = "json"`, schemas as JSON Schema),
//! so Foxglove opens the file without plugins; byte fields are base64, as
//! the Foxglove JSON schemas specify. Log times are the recorder's clock
//! (by default the time since the recorder was made; give the simulator's
//! clock, or the arm controller's, with [`Recorder::with_clock`]).
//!
//! ```
//! use vgr_drivers::image_sequence::ImageSequence;
//! use vgr_drivers::record::{CameraRole, Recorded, Recorder};
//! use vgr_hal::Camera;
//!
//! let recorder = Recorder::in_memory()?;
//! let images = vec![image::GrayImage::new(4, 3)];
//! let mut camera = Recorded::camera(ImageSequence::from_images(images), &recorder, CameraRole::Eye);
//! camera.capture()?;
//! let log = recorder.finish()?;
//! assert_eq!(log.messages, 2); // the image and the capture result
//! assert!(log.bytes.is_some_and(|b| b.starts_with(b"\x89MCAP0\r\n")));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::HashMap;
use std::fs::File;
use std::io::{self, BufWriter, Cursor, Seek, Write};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use base64::Engine as _;
use serde::{Deserialize, Serialize};
use thiserror::Error;
use vgr_hal::{Arm, Camera, ErrorKind, ErrorType, Frame, GripOutcome, Gripper, Opening, WorldPose};

/// The topics [`Recorded`] devices write.
pub mod topics {
    /// Eye-in-hand frames (`foxglove.CompressedImage`).
    pub const EYE_IMAGE: &str = "/eye/image";
    /// Eye-in-hand capture results (`vgr.Capture`).
    pub const EYE_CAPTURE: &str = "/eye/capture";
    /// Side-camera frames (`foxglove.CompressedImage`).
    pub const SIDE_IMAGE: &str = "/side/image";
    /// Side-camera capture results (`vgr.Capture`).
    pub const SIDE_CAPTURE: &str = "/side/capture";
    /// Arm calls (`vgr.ArmCall`).
    pub const ARM_CALL: &str = "/arm/call";
    /// The tool frame (`foxglove.FrameTransform`).
    pub const ARM_TOOL: &str = "/arm/tool";
    /// Gripper calls (`vgr.GripperCall`).
    pub const GRIPPER_CALL: &str = "/gripper/call";
}

/// The JSON Schemas of the messages, by schema name.
pub mod schemas {
    /// `foxglove.Time` as it appears inside the Foxglove schemas.
    const TIME: &str = r#"{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#;

    /// `foxglove.CompressedImage`.
    pub fn compressed_image() -> String {
        format!(
            r#"{{"title":"foxglove.CompressedImage","description":"A compressed image","type":"object","properties":{{"timestamp":{TIME},"frame_id":{{"type":"string"}},"data":{{"type":"string","contentEncoding":"base64"}},"format":{{"type":"string"}}}}}}"#
        )
    }

    /// `foxglove.FrameTransform`.
    pub fn frame_transform() -> String {
        let vector = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}}"#;
        let quaternion = r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#;
        format!(
            r#"{{"title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space","type":"object","properties":{{"timestamp":{TIME},"parent_frame_id":{{"type":"string"}},"child_frame_id":{{"type":"string"}},"translation":{vector},"rotation":{quaternion}}}}}"#
        )
    }

    /// `foxglove.ImageAnnotations`: circles, points and texts on an image.
    pub fn image_annotations() -> String {
        let point =
            r#"{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"}}}"#;
        let color = r#"{"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}}"#;
        format!(
            r#"{{"title":"foxglove.ImageAnnotations","description":"Array of annotations for a 2D image","type":"object","properties":{{"circles":{{"type":"array","items":{{"type":"object","properties":{{"timestamp":{TIME},"position":{point},"diameter":{{"type":"number"}},"thickness":{{"type":"number"}},"fill_color":{color},"outline_color":{color}}}}}}},"points":{{"type":"array","items":{{"type":"object","properties":{{"timestamp":{TIME},"type":{{"type":"integer"}},"points":{{"type":"array","items":{point}}},"outline_color":{color},"outline_colors":{{"type":"array","items":{color}}},"fill_color":{color},"thickness":{{"type":"number"}}}}}}}},"texts":{{"type":"array","items":{{"type":"object","properties":{{"timestamp":{TIME},"position":{point},"text":{{"type":"string"}},"font_size":{{"type":"number"}},"text_color":{color},"background_color":{color}}}}}}}}}}}"#
        )
    }

    /// Any vgr message: an object whose fields the crate docs describe.
    pub fn vgr(name: &str) -> String {
        format!(r#"{{"title":"{name}","type":"object"}}"#)
    }
}

/// What went wrong writing a recording.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The MCAP writer failed.
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// The file could not be created.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: io::Error,
    },
    /// A message could not be encoded.
    #[error("encoding a {what} message: {reason}")]
    Encode {
        /// The message.
        what: String,
        /// Why.
        reason: String,
    },
    /// The recorder was already finished.
    #[error("the recorder is finished")]
    Finished,
}

/// The bytes or the file a recording goes to.
enum Sink {
    File(BufWriter<File>),
    Memory(Cursor<Vec<u8>>),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Memory(m) => m.write(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Memory(m) => m.flush(),
        }
    }
}

impl Seek for Sink {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        match self {
            Sink::File(f) => f.seek(pos),
            Sink::Memory(m) => m.seek(pos),
        }
    }
}

/// A clock for log times.
pub type RecordClock = Box<dyn FnMut() -> Duration + Send>;

struct Inner {
    writer: Option<mcap::Writer<Sink>>,
    channels: HashMap<String, u16>,
    clock: RecordClock,
    /// The first error a device wrapper met (it cannot return it).
    error: Option<RecordError>,
    messages: u64,
    /// The timestamp of the last frame of each camera (eye, side), ns.
    last_frame_ns: [Option<u64>; 2],
}

/// One MCAP recording, shared by the [`Recorded`] devices (and the cell's
/// recorder in vgr-cell) that write to it. Cloning shares it.
#[derive(Clone)]
pub struct Recorder {
    inner: Arc<Mutex<Inner>>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").finish_non_exhaustive()
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingSummary {
    /// Messages written.
    pub messages: u64,
    /// The file's bytes, for a recording made with [`Recorder::in_memory`].
    pub bytes: Option<Vec<u8>>,
}

impl Recorder {
    /// A recording into the file at `path` (created or truncated).
    pub fn create(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::with_sink(Sink::File(BufWriter::new(file)))
    }

    /// A recording into memory; [`Recorder::finish`] returns the bytes.
    pub fn in_memory() -> Result<Self, RecordError> {
        Self::with_sink(Sink::Memory(Cursor::new(Vec::new())))
    }

    fn with_sink(sink: Sink) -> Result<Self, RecordError> {
        // No compression: the frames are PNG already, and the compressors
        // would bring C code into the build.
        let writer = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .create(sink)?;
        let start = Instant::now();
        Ok(Self {
            inner: Arc::new(Mutex::new(Inner {
                writer: Some(writer),
                channels: HashMap::new(),
                clock: Box::new(move || start.elapsed()),
                error: None,
                messages: 0,
                last_frame_ns: [None, None],
            })),
        })
    }

    /// Takes log times from `clock` from now on (e.g. the simulator's
    /// clock, so a replay reproduces the cycle times).
    #[must_use]
    pub fn with_clock(self, clock: impl FnMut() -> Duration + Send + 'static) -> Self {
        self.lock().clock = Box::new(clock);
        self
    }

    /// Replaces the clock (e.g. for cycles run on another simulated cell).
    pub fn set_clock(&self, clock: impl FnMut() -> Duration + Send + 'static) {
        self.lock().clock = Box::new(clock);
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic while holding the lock cannot leave the writer half
        // updated in a way later writes care about: take it anyway.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The recorder's clock now, ns. Log times follow the clock; a clock
    /// set with [`Recorder::set_clock`] may start earlier than the last
    /// message, and the file keeps the write order.
    pub fn now_ns(&self) -> u64 {
        let mut inner = self.lock();
        u64::try_from((inner.clock)().as_nanos()).unwrap_or(u64::MAX)
    }

    /// The timestamp (ns) of the last frame recorded from `role`'s camera:
    /// the one an image annotation for that frame must carry.
    pub fn last_frame_time_ns(&self, role: CameraRole) -> Option<u64> {
        self.lock().last_frame_ns[usize::from(role == CameraRole::Side)]
    }

    /// Writes `message` as JSON on `topic` (schema `schema_name`, JSON
    /// Schema `schema`) at the recorder's clock; returns the log time, ns.
    pub fn write_json<T: Serialize + ?Sized>(
        &self,
        topic: &str,
        schema_name: &str,
        schema: &str,
        message: &T,
    ) -> Result<u64, RecordError> {
        let data = serde_json::to_vec(message).map_err(|e| RecordError::Encode {
            what: schema_name.to_string(),
            reason: e.to_string(),
        })?;
        let log_time = self.now_ns();
        self.write_raw(topic, schema_name, schema, &data, log_time)?;
        Ok(log_time)
    }

    fn write_raw(
        &self,
        topic: &str,
        schema_name: &str,
        schema: &str,
        data: &[u8],
        log_time: u64,
    ) -> Result<(), RecordError> {
        let mut inner = self.lock();
        let inner = &mut *inner;
        let writer = inner.writer.as_mut().ok_or(RecordError::Finished)?;
        let channel_id = match inner.channels.get(topic) {
            Some(&id) => id,
            None => {
                let schema_id = writer.add_schema(schema_name, "jsonschema", schema.as_bytes())?;
                let id = writer.add_channel(schema_id, topic, "json", &Default::default())?;
                inner.channels.insert(topic.to_string(), id);
                id
            }
        };
        let sequence = u32::try_from(inner.messages).unwrap_or(u32::MAX);
        writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence,
                log_time,
                publish_time: log_time,
            },
            data,
        )?;
        inner.messages += 1;
        Ok(())
    }

    /// Keeps the first error a device wrapper met, to be returned by
    /// [`Recorder::finish`].
    fn note(&self, result: Result<(), RecordError>) {
        if let Err(e) = result {
            self.lock().error.get_or_insert(e);
        }
    }

    /// Writes the file's index and closes it. Errors: the first error any
    /// device wrapper met while recording, or the writer's.
    pub fn finish(&self) -> Result<RecordingSummary, RecordError> {
        let mut inner = self.lock();
        let mut writer = inner.writer.take().ok_or(RecordError::Finished)?;
        writer.finish()?;
        if let Some(e) = inner.error.take() {
            return Err(e);
        }
        let bytes = match writer.into_inner() {
            Sink::Memory(m) => Some(m.into_inner()),
            Sink::File(mut f) => {
                f.flush().map_err(|source| RecordError::Io {
                    path: "(recording)".into(),
                    source,
                })?;
                None
            }
        };
        Ok(RecordingSummary {
            messages: inner.messages,
            bytes,
        })
    }
}

/// A recorded device error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorMessage {
    /// Its kind.
    pub kind: ErrorKind,
    /// Its text.
    pub message: String,
}

impl ErrorMessage {
    fn of<E: vgr_hal::Error>(e: &E) -> Self {
        Self {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

/// `vgr.Capture`: one capture of a camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaptureMessage {
    /// The frame's sequence number, when one was delivered (its image is
    /// the camera's image message just before).
    pub sequence: Option<u64>,
    /// The frame's timestamp, ns, when it had one.
    pub timestamp_ns: Option<u64>,
    /// The error, when the capture failed.
    pub error: Option<ErrorMessage>,
}

/// An arm call.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmCall {
    /// `pose()`.
    Pose,
    /// `move_to(target)`.
    MoveTo {
        /// The target.
        target: WorldPose,
    },
}

/// `vgr.ArmCall`: one arm call and its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmMessage {
    /// The call.
    pub call: ArmCall,
    /// The pose `pose()` returned.
    pub pose: Option<WorldPose>,
    /// The error, when the call failed.
    pub error: Option<ErrorMessage>,
}

/// A gripper call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperCall {
    /// `open()`.
    Open,
    /// `close()`.
    Close,
    /// `open_to(width_mm)`.
    OpenTo,
}

/// `vgr.GripperCall`: one gripper call and its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperMessage {
    /// The call.
    pub call: GripperCall,
    /// What `close()` reported: the jaw width when holding, `None` when
    /// empty (or for `open()` and `open_to()`).
    pub holding_mm: Option<f64>,
    /// The width `open_to()` asked for, mm (absent for the other calls).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_mm: Option<f64>,
    /// How far `open_to()` opened the jaws, mm; `None` when fully
    /// ([`vgr_hal::Opening::Full`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opened_mm: Option<f64>,
    /// The error, when the call failed.
    pub error: Option<ErrorMessage>,
}

impl GripperMessage {
    /// A message for `call` with no values and no error.
    fn of(call: GripperCall) -> Self {
        Self {
            call,
            holding_mm: None,
            width_mm: None,
            opened_mm: None,
            error: None,
        }
    }
}

/// Which camera a [`Recorded`] camera is, for its topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraRole {
    /// The eye-in-hand camera: `/eye/…`.
    Eye,
    /// The side camera: `/side/…`.
    Side,
}

impl CameraRole {
    /// Its image topic.
    pub fn image_topic(self) -> &'static str {
        match self {
            CameraRole::Eye => topics::EYE_IMAGE,
            CameraRole::Side => topics::SIDE_IMAGE,
        }
    }

    /// Its capture topic.
    pub fn capture_topic(self) -> &'static str {
        match self {
            CameraRole::Eye => topics::EYE_CAPTURE,
            CameraRole::Side => topics::SIDE_CAPTURE,
        }
    }

    fn frame_id(self) -> &'static str {
        match self {
            CameraRole::Eye => "eye_camera",
            CameraRole::Side => "side_camera",
        }
    }
}

/// `foxglove.Time` of `ns`.
pub fn foxglove_time(ns: u64) -> serde_json::Value {
    serde_json::json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

/// A device that behaves exactly like `device` and logs every call to its
/// [`Recorder`].
#[derive(Debug)]
pub struct Recorded<D> {
    device: D,
    recorder: Recorder,
    role: CameraRole,
}

impl<D> Recorded<D> {
    /// Records the camera `camera` as `role`.
    pub fn camera(camera: D, recorder: &Recorder, role: CameraRole) -> Self {
        Self {
            device: camera,
            recorder: recorder.clone(),
            role,
        }
    }

    /// Records the arm or gripper `device`.
    pub fn device(device: D, recorder: &Recorder) -> Self {
        Self {
            device,
            recorder: recorder.clone(),
            role: CameraRole::Eye,
        }
    }

    /// Gives the device back.
    pub fn into_inner(self) -> D {
        self.device
    }

    /// The device.
    pub fn inner_mut(&mut self) -> &mut D {
        &mut self.device
    }
}

impl<D: ErrorType> ErrorType for Recorded<D> {
    type Error = D::Error;
}

impl<C: Camera> Camera for Recorded<C> {
    fn capture(&mut self) -> Result<Frame, C::Error> {
        let result = self.device.capture();
        let role = self.role;
        let logged = (|| {
            let message = match &result {
                Ok(frame) => {
                    let mut png = Vec::new();
                    frame
                        .image
                        .write_with_encoder(image::codecs::png::PngEncoder::new(&mut png))
                        .map_err(|e| RecordError::Encode {
                            what: "foxglove.CompressedImage".into(),
                            reason: e.to_string(),
                        })?;
                    let stamp = frame.timestamp.map_or_else(
                        || self.recorder.now_ns(),
                        |t| u64::try_from(t.as_nanos()).unwrap_or(u64::MAX),
                    );
                    self.recorder.lock().last_frame_ns[usize::from(role == CameraRole::Side)] =
                        Some(stamp);
                    self.recorder.write_json(
                        role.image_topic(),
                        "foxglove.CompressedImage",
                        &schemas::compressed_image(),
                        &serde_json::json!({
                            "timestamp": foxglove_time(stamp),
                            "frame_id": role.frame_id(),
                            "data": base64::engine::general_purpose::STANDARD.encode(&png),
                            "format": "png",
                        }),
                    )?;
                    CaptureMessage {
                        sequence: Some(frame.sequence),
                        timestamp_ns: frame
                            .timestamp
                            .map(|t| u64::try_from(t.as_nanos()).unwrap_or(u64::MAX)),
                        error: None,
                    }
                }
                Err(e) => CaptureMessage {
                    sequence: None,
                    timestamp_ns: None,
                    error: Some(ErrorMessage::of(e)),
                },
            };
            self.recorder
                .write_json(
                    role.capture_topic(),
                    "vgr.Capture",
                    &schemas::vgr("vgr.Capture"),
                    &message,
                )
                .map(|_| ())
        })();
        self.recorder.note(logged);
        result
    }
}

impl<A: Arm> Recorded<A> {
    fn log_arm(&self, call: ArmCall, result: Result<Option<WorldPose>, ErrorMessage>) {
        let (pose, error) = match result {
            Ok(pose) => (pose, None),
            Err(e) => (None, Some(e)),
        };
        let tool = match (&error, call, pose) {
            (None, _, Some(p)) | (None, ArmCall::MoveTo { target: p }, _) => Some(p),
            _ => None,
        };
        let message = ArmMessage { call, pose, error };
        let logged = self
            .recorder
            .write_json(topics::ARM_CALL, "vgr.ArmCall", &schemas::vgr("vgr.ArmCall"), &message)
            .and_then(|log_time| match tool {
                Some(p) => self
                    .recorder
                    .write_json(
                        topics::ARM_TOOL,
                        "foxglove.FrameTransform",
                        &schemas::frame_transform(),
                        &serde_json::json!({
                            "timestamp": foxglove_time(log_time),
                            "parent_frame_id": "world",
                            "child_frame_id": "tool",
                            "translation": { "x": p.x / 1000.0, "y": p.y / 1000.0, "z": p.z / 1000.0 },
                            "rotation": { "x": 0.0, "y": 0.0, "z": (p.theta / 2.0).sin(), "w": (p.theta / 2.0).cos() },
                        }),
                    )
                    .map(|_| ()),
                None => Ok(()),
            });
        self.recorder.note(logged);
    }
}

impl<A: Arm> Arm for Recorded<A> {
    fn pose(&mut self) -> Result<WorldPose, A::Error> {
        let result = self.device.pose();
        self.log_arm(
            ArmCall::Pose,
            result.as_ref().map(|p| Some(*p)).map_err(ErrorMessage::of),
        );
        result
    }

    fn move_to(&mut self, target: WorldPose) -> Result<(), A::Error> {
        let result = self.device.move_to(target);
        self.log_arm(
            ArmCall::MoveTo { target },
            result.as_ref().map(|_| None).map_err(ErrorMessage::of),
        );
        result
    }
}

impl<G: Gripper> Recorded<G> {
    fn log_gripper(&self, message: GripperMessage) {
        let logged = self
            .recorder
            .write_json(
                topics::GRIPPER_CALL,
                "vgr.GripperCall",
                &schemas::vgr("vgr.GripperCall"),
                &message,
            )
            .map(|_| ());
        self.recorder.note(logged);
    }
}

impl<G: Gripper> Gripper for Recorded<G> {
    fn open(&mut self) -> Result<(), G::Error> {
        let result = self.device.open();
        self.log_gripper(GripperMessage {
            error: result.as_ref().err().map(ErrorMessage::of),
            ..GripperMessage::of(GripperCall::Open)
        });
        result
    }

    fn close(&mut self) -> Result<GripOutcome, G::Error> {
        let result = self.device.close();
        let holding_mm = match &result {
            Ok(GripOutcome::Holding { width_mm }) => Some(*width_mm),
            _ => None,
        };
        self.log_gripper(GripperMessage {
            holding_mm,
            error: result.as_ref().err().map(ErrorMessage::of),
            ..GripperMessage::of(GripperCall::Close)
        });
        result
    }

    fn open_to(&mut self, width_mm: f64) -> Result<Opening, G::Error> {
        let result = self.device.open_to(width_mm);
        let opened_mm = match &result {
            Ok(Opening::Width { width_mm }) => Some(*width_mm),
            _ => None,
        };
        self.log_gripper(GripperMessage {
            width_mm: Some(width_mm),
            opened_mm,
            error: result.as_ref().err().map(ErrorMessage::of),
            ..GripperMessage::of(GripperCall::OpenTo)
        });
        result
    }
}
