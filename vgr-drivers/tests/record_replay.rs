//! Recording device calls to MCAP and replaying them: the round trip, the
//! divergence report, and damaged files.

#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use vgr_drivers::image_sequence::ImageSequence;
use vgr_drivers::record::{CameraRole, Recorded, Recorder, topics};
use vgr_drivers::replay::{Divergence, ReplayLog, ReplayedError, Tolerance};
use vgr_hal::{
    Arm, Camera, Error as _, ErrorKind, ErrorType, GripOutcome, Gripper, Opening, WorldPose,
};

/// An arm that moves exactly, refuses z < 0 and faults on its third move.
#[derive(Debug, Default)]
struct TestArm {
    pose: Option<WorldPose>,
    moves: u32,
}

#[derive(Debug, thiserror::Error)]
#[error("test arm: {0:?}")]
struct TestError(ErrorKind);

impl vgr_hal::Error for TestError {
    fn kind(&self) -> ErrorKind {
        self.0
    }
}

impl ErrorType for TestArm {
    type Error = TestError;
}

impl Arm for TestArm {
    fn pose(&mut self) -> Result<WorldPose, TestError> {
        Ok(self.pose.unwrap_or(WorldPose::new(0.0, 0.0, 200.0, 0.0)))
    }
    fn move_to(&mut self, target: WorldPose) -> Result<(), TestError> {
        self.moves += 1;
        if target.z < 0.0 {
            return Err(TestError(ErrorKind::OutOfWorkspace));
        }
        if self.moves == 3 {
            return Err(TestError(ErrorKind::Fault));
        }
        self.pose = Some(target);
        Ok(())
    }
}

/// A gripper that holds 42 mm on every second close.
#[derive(Debug, Default)]
struct TestGripper(u32);

impl ErrorType for TestGripper {
    type Error = TestError;
}

impl Gripper for TestGripper {
    fn open(&mut self) -> Result<(), TestError> {
        Ok(())
    }
    fn close(&mut self) -> Result<GripOutcome, TestError> {
        self.0 += 1;
        Ok(if self.0.is_multiple_of(2) {
            GripOutcome::Holding { width_mm: 42.0 }
        } else {
            GripOutcome::Empty
        })
    }
    fn open_to(&mut self, width_mm: f64) -> Result<Opening, TestError> {
        Ok(Opening::Width {
            width_mm: width_mm.clamp(5.0, 90.0),
        })
    }
}

/// A gripper that cannot pre-shape: `open_to` is the trait's default.
#[derive(Debug, Default)]
struct OpenCloseGripper;

impl ErrorType for OpenCloseGripper {
    type Error = TestError;
}

impl Gripper for OpenCloseGripper {
    fn open(&mut self) -> Result<(), TestError> {
        Ok(())
    }
    fn close(&mut self) -> Result<GripOutcome, TestError> {
        Ok(GripOutcome::Empty)
    }
}

fn images(n: u8) -> Vec<image::GrayImage> {
    (0..n)
        .map(|k| image::GrayImage::from_fn(16, 8, |x, y| image::Luma([(x * 13 + y * 7) as u8 ^ k])))
        .collect()
}

/// The script every test drives: captures, arm calls, gripper calls.
fn drive<E: Camera, S: Camera, A: Arm, G: Gripper>(
    eye: &mut E,
    side: &mut S,
    arm: &mut A,
    gripper: &mut G,
    last_target: WorldPose,
) -> Vec<String> {
    let mut out = Vec::new();
    for _ in 0..2 {
        out.push(format!(
            "{:?}",
            eye.capture().map(|f| (f.sequence, f.image.into_raw()))
        ));
    }
    out.push(format!(
        "{:?}",
        side.capture().map(|f| f.sequence).map_err(|e| e.kind())
    ));
    out.push(format!("{:?}", arm.pose()));
    for target in [
        WorldPose::new(10.0, 0.0, 100.0, 0.5),
        WorldPose::new(0.0, 0.0, -1.0, 0.0),
        WorldPose::new(20.0, 5.0, 90.0, 0.0),
        last_target,
    ] {
        out.push(format!("{:?}", arm.move_to(target).map_err(|e| e.kind())));
    }
    out.push(format!("{:?}", arm.pose()));
    out.push(format!("{:?}", gripper.close()));
    out.push(format!("{:?}", gripper.close()));
    out.push(format!("{:?}", gripper.open_to(120.0)));
    out.push(format!("{:?}", gripper.open()));
    out
}

fn recording() -> (Vec<String>, Vec<u8>) {
    let recorder = Recorder::in_memory().unwrap();
    let mut eye = Recorded::camera(
        ImageSequence::from_images(images(2)),
        &recorder,
        CameraRole::Eye,
    );
    // The side camera has one frame and then ends: a recorded error.
    let mut side = Recorded::camera(
        ImageSequence::from_images(Vec::new()),
        &recorder,
        CameraRole::Side,
    );
    let mut arm = Recorded::device(TestArm::default(), &recorder);
    let mut gripper = Recorded::device(TestGripper::default(), &recorder);
    let live = drive(
        &mut eye,
        &mut side,
        &mut arm,
        &mut gripper,
        WorldPose::new(5.0, 5.0, 50.0, 0.0),
    );
    let summary = recorder.finish().unwrap();
    (live, summary.bytes.unwrap())
}

#[test]
fn a_replay_answers_every_call_as_recorded() {
    let (live, bytes) = recording();
    let log = ReplayLog::from_bytes(&bytes).unwrap();
    assert_eq!(log.call_counts(), [2, 1, 6, 4]);
    let mut d = log.devices(Tolerance::default());
    let replayed = drive(
        &mut d.eye,
        &mut d.side,
        &mut d.arm,
        &mut d.gripper,
        WorldPose::new(5.0, 5.0, 50.0, 0.0),
    );
    assert_eq!(replayed, live);
    assert_eq!(d.divergence(), None);
    assert_eq!(d.remaining(), [0, 0, 0, 0]);
    // The recorded errors keep their kinds: the side camera's end, the
    // refused move, the fault on the third move.
    assert!(live[2].contains("Disconnected"), "{}", live[2]);
    assert!(
        live[5].contains("OutOfWorkspace") && live[6].contains("Fault"),
        "{live:?}"
    );
    // The pre-shaping open, clamped to the jaws' 90 mm.
    assert_eq!(live[11], "Ok(Width { width_mm: 90.0 })");
}

#[test]
fn a_pre_shaping_open_replays_its_opening_and_a_different_width_diverges() {
    let recorder = Recorder::in_memory().unwrap();
    let mut shaping = Recorded::device(TestGripper::default(), &recorder);
    let mut full = Recorded::device(OpenCloseGripper, &recorder);
    assert_eq!(
        shaping.open_to(30.0).unwrap(),
        Opening::Width { width_mm: 30.0 }
    );
    assert_eq!(full.open_to(30.0).unwrap(), Opening::Full);
    assert_eq!(
        shaping.open_to(40.0).unwrap(),
        Opening::Width { width_mm: 40.0 }
    );
    let bytes = recorder.finish().unwrap().bytes.unwrap();
    let log = ReplayLog::from_bytes(&bytes).unwrap();
    assert_eq!(log.call_counts(), [0, 0, 0, 3]);
    let mut gripper = log.devices(Tolerance::default()).gripper;
    assert_eq!(
        gripper.open_to(30.0).unwrap(),
        Opening::Width { width_mm: 30.0 }
    );
    assert_eq!(gripper.open_to(30.0).unwrap(), Opening::Full);
    assert!(matches!(
        gripper.open_to(45.0),
        Err(ReplayedError::Diverged(Divergence { ref recorded, ref now, .. }))
            if recorded == "open_to(40.000 mm)" && now == "open_to(45.000 mm)"
    ));
}

#[test]
fn a_different_command_is_the_first_divergence() {
    let (_, bytes) = recording();
    let log = ReplayLog::from_bytes(&bytes).unwrap();
    let mut d = log.devices(Tolerance::default());
    let replayed = drive(
        &mut d.eye,
        &mut d.side,
        &mut d.arm,
        &mut d.gripper,
        WorldPose::new(5.0, 5.5, 50.0, 0.0),
    );
    let divergence = d.divergence().expect("the last move differs");
    assert_eq!(divergence.device, "arm");
    assert_eq!(divergence.recorded, "move_to(5, 5, 50, 0)");
    assert_eq!(divergence.now, "move_to(5, 5.5, 50, 0)");
    // The diverging move fails as disconnected, and so does every later call.
    assert!(replayed[7].contains("Disconnected"), "{replayed:?}");
    assert!(
        replayed[8..].iter().all(|r| r.contains("Diverged")),
        "{replayed:?}"
    );
    let mut camera = d.eye;
    let e = camera.capture().unwrap_err();
    assert!(matches!(e, ReplayedError::Diverged(_)));
}

#[test]
fn the_file_has_the_documented_channels_and_schemas() {
    let (_, bytes) = recording();
    let mut topics_seen = std::collections::BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        assert_eq!(message.channel.message_encoding, "json");
        topics_seen.insert(message.channel.topic.clone(), schema);
    }
    let expected = [
        (topics::EYE_IMAGE, "foxglove.CompressedImage"),
        (topics::EYE_CAPTURE, "vgr.Capture"),
        (topics::SIDE_CAPTURE, "vgr.Capture"),
        (topics::ARM_CALL, "vgr.ArmCall"),
        (topics::ARM_TOOL, "foxglove.FrameTransform"),
        (topics::GRIPPER_CALL, "vgr.GripperCall"),
    ];
    for (topic, schema) in expected {
        assert_eq!(
            topics_seen.get(topic).map(String::as_str),
            Some(schema),
            "{topics_seen:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// A truncated recording is an error; a recording with flipped bytes is
    /// an error or a log (a flip inside a JSON string may go unnoticed) —
    /// never a panic, and replaying whatever was read never panics either.
    #[test]
    fn damaged_files_are_errors_never_panics(
        cut in 0usize..4096,
        flips in prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 0..6),
    ) {
        let (_, bytes) = recording();
        let truncated = &bytes[..cut.min(bytes.len().saturating_sub(1))];
        prop_assert!(ReplayLog::from_bytes(truncated).is_err());
        let mut flipped = bytes.clone();
        for (at, mask) in &flips {
            let i = at.index(flipped.len());
            flipped[i] ^= mask;
        }
        if let Ok(log) = ReplayLog::from_bytes(&flipped) {
            let mut d = log.devices(Tolerance::default());
            let _ = drive(&mut d.eye, &mut d.side, &mut d.arm, &mut d.gripper, WorldPose::new(5.0, 5.0, 50.0, 0.0));
        }
    }
}
