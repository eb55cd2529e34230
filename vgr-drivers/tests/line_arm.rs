//! The line-protocol arm driver against a small controller thread over a
//! loopback TCP socket (127.0.0.1 only).

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use proptest::prelude::*;
use vgr_drivers::line::{LineArm, LineArmError, format_pose, parse_pose};
use vgr_hal::{Arm, Error as _, ErrorKind, WorldPose};

/// How the controller misbehaves, if at all.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Normal,
    /// Reply FAULT to this MOVE (counting from 1).
    FaultAtMove(u32),
    /// Never reply to anything.
    Silent,
    /// Close the connection right after replying to this many commands.
    HangUpAfter(u32),
    /// Reply garbage.
    Garbage,
}

/// The controller's workspace: x, y ∈ [−200, 200], z ∈ [0, 300] mm,
/// θ ∈ [−180, 180] degrees.
fn in_range(v: &[f64; 4]) -> bool {
    v[0].abs() <= 200.0
        && v[1].abs() <= 200.0
        && (0.0..=300.0).contains(&v[2])
        && v[3].abs() <= 180.0
}

/// What the controller thread answers to one command line.
fn respond(line: &str, pose: &mut [f64; 4], moves: &mut u32, mode: Mode) -> String {
    let mut words = line.split_ascii_whitespace();
    match words.next() {
        Some("WHERE") if words.next().is_none() => {
            format!("POS {} {} {} {}", pose[0], pose[1], pose[2], pose[3])
        }
        Some("MOVE") => {
            let nums: Vec<Option<f64>> = words
                .map(|w| w.parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            if nums.len() != 4 || nums.iter().any(Option::is_none) {
                return format!("ERR SYNTAX bad MOVE arguments: {line:?}");
            }
            let v = [
                nums[0].unwrap(),
                nums[1].unwrap(),
                nums[2].unwrap(),
                nums[3].unwrap(),
            ];
            if !in_range(&v) {
                return "ERR RANGE target outside the workspace".into();
            }
            *moves += 1;
            if mode == Mode::FaultAtMove(*moves) {
                return "ERR FAULT joint 2 following error".into();
            }
            *pose = v;
            "OK".into()
        }
        _ => format!("ERR SYNTAX unknown command {line:?}"),
    }
}

/// Starts a one-connection controller on an ephemeral loopback port.
fn controller(mode: Mode) -> (TcpStream, JoinHandle<[f64; 4]>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let handle = thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        let mut writer = stream.try_clone().unwrap();
        let reader = BufReader::new(stream);
        let mut pose = [0.0, 0.0, 200.0, 0.0];
        let mut moves = 0;
        for (count, line) in reader.lines().enumerate() {
            let Ok(line) = line else { break };
            let reply = match mode {
                Mode::Silent => continue,
                Mode::Garbage => "WHAT?".to_string(),
                _ => respond(&line, &mut pose, &mut moves, mode),
            };
            if writer.write_all(format!("{reply}\n").as_bytes()).is_err() {
                break;
            }
            if mode == Mode::HangUpAfter(count as u32 + 1) {
                break;
            }
        }
        pose
    });
    let client = TcpStream::connect(addr).unwrap();
    client
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    (client, handle)
}

#[test]
fn moves_and_reads_back_the_pose_over_tcp() {
    let (stream, handle) = controller(Mode::Normal);
    let mut arm = LineArm::new(stream);
    let start = arm.pose().unwrap();
    assert_eq!(start, WorldPose::new(0.0, 0.0, 200.0, 0.0));
    let target = WorldPose::new(12.5, -40.25, 150.0, 0.6);
    arm.move_to(target).unwrap();
    let back = arm.pose().unwrap();
    assert!((back.x - 12.5).abs() < 1e-9 && (back.y + 40.25).abs() < 1e-9);
    // θ travels in degrees with 6 decimals.
    assert!((back.theta - 0.6).abs() < 1e-7, "{}", back.theta);
    drop(arm);
    let final_pose = handle.join().unwrap();
    assert_eq!(final_pose[2], 150.0);
}

#[test]
fn out_of_range_is_out_of_workspace_and_the_arm_stays() {
    let (stream, handle) = controller(Mode::Normal);
    let mut arm = LineArm::new(stream);
    arm.move_to(WorldPose::new(10.0, 10.0, 100.0, 0.0)).unwrap();
    for bad in [
        WorldPose::new(250.0, 0.0, 100.0, 0.0),
        WorldPose::new(0.0, 0.0, -1.0, 0.0),
        WorldPose::new(0.0, 0.0, 100.0, 3.5),
    ] {
        let err = arm.move_to(bad).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::OutOfWorkspace, "{err}");
    }
    assert_eq!(arm.pose().unwrap(), WorldPose::new(10.0, 10.0, 100.0, 0.0));
    drop(arm);
    handle.join().unwrap();
}

#[test]
fn a_nan_target_is_refused_before_anything_is_sent() {
    let (stream, handle) = controller(Mode::Normal);
    let mut arm = LineArm::new(stream);
    let err = arm
        .move_to(WorldPose::new(f64::NAN, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert!(matches!(err, LineArmError::NotFinite(_)));
    assert_eq!(err.kind(), ErrorKind::Other);
    assert_eq!(arm.pose().unwrap().z, 200.0);
    drop(arm);
    handle.join().unwrap();
}

#[test]
fn the_controller_rejects_malformed_commands() {
    let (stream, handle) = controller(Mode::Normal);
    let mut arm = LineArm::new(stream);
    for raw in [
        "MOVE 1 2 banana 4",
        "MOVE 1 2 3",
        "MOVE 1 2 3 4 5",
        "MOVE NaN 0 0 0",
        "JUMP",
        "",
    ] {
        let err = arm.transact(raw).unwrap_err();
        match &err {
            LineArmError::Rejected { code, .. } => assert_eq!(code, "SYNTAX", "{raw:?}"),
            other => panic!("{raw:?}: {other}"),
        }
        assert_eq!(err.kind(), ErrorKind::Other);
    }
    assert_eq!(arm.pose().unwrap(), WorldPose::new(0.0, 0.0, 200.0, 0.0));
    drop(arm);
    handle.join().unwrap();
}

#[test]
fn a_controller_fault_surfaces_as_fault() {
    let (stream, handle) = controller(Mode::FaultAtMove(2));
    let mut arm = LineArm::new(stream);
    arm.move_to(WorldPose::new(1.0, 0.0, 100.0, 0.0)).unwrap();
    let err = arm
        .move_to(WorldPose::new(2.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Fault, "{err}");
    drop(arm);
    handle.join().unwrap();
}

#[test]
fn silence_is_a_timeout_and_a_hang_up_is_disconnected() {
    let (stream, _handle) = controller(Mode::Silent);
    stream
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut arm = LineArm::new(stream);
    let err = arm.pose().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Timeout, "{err}");

    let (stream, handle) = controller(Mode::HangUpAfter(1));
    let mut arm = LineArm::new(stream);
    arm.move_to(WorldPose::new(1.0, 0.0, 100.0, 0.0)).unwrap();
    handle.join().unwrap();
    let err = arm
        .move_to(WorldPose::new(2.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Disconnected, "{err}");
}

#[test]
fn a_reply_outside_the_protocol_is_a_protocol_error() {
    let (stream, handle) = controller(Mode::Garbage);
    let mut arm = LineArm::new(stream);
    assert!(matches!(arm.pose(), Err(LineArmError::Protocol(_))));
    assert!(matches!(
        arm.move_to(WorldPose::new(0.0, 0.0, 100.0, 0.0)),
        Err(LineArmError::Protocol(_))
    ));
    drop(arm);
    handle.join().unwrap();
}

/// An in-memory controller for the property test: replies to each command
/// as `respond` would, with no sockets.
struct InMemory {
    pose: [f64; 4],
    moves: u32,
    pending: Vec<u8>,
    replies: std::collections::VecDeque<u8>,
}

impl Write for InMemory {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        for &b in buf {
            if b == b'\n' {
                let line = String::from_utf8_lossy(&self.pending).to_string();
                self.pending.clear();
                let reply = respond(&line, &mut self.pose, &mut self.moves, Mode::Normal);
                self.replies
                    .extend(reply.bytes().chain(std::iter::once(b'\n')));
            } else {
                self.pending.push(b);
            }
        }
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Read for InMemory {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.replies.len());
        for b in buf.iter_mut().take(n) {
            *b = self.replies.pop_front().unwrap();
        }
        Ok(n)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn any_target_either_moves_exactly_or_is_refused_with_the_right_kind(
        x in prop_oneof![-300.0f64..300.0, Just(f64::NAN), Just(f64::INFINITY)],
        y in -300.0f64..300.0, z in -50.0f64..400.0, t in -4.0f64..4.0,
    ) {
        let mut arm = LineArm::new(InMemory { pose: [0.0, 0.0, 200.0, 0.0], moves: 0, pending: Vec::new(), replies: Default::default() });
        let target = WorldPose::new(x, y, z, t);
        match arm.move_to(target) {
            Ok(()) => {
                let p = arm.pose().unwrap();
                prop_assert!((p.x - x).abs() < 1e-4 && (p.y - y).abs() < 1e-4 && (p.z - z).abs() < 1e-4);
                prop_assert!((p.theta - t).abs() < 1e-7);
            }
            Err(e) if !target.is_finite() => prop_assert_eq!(e.kind(), ErrorKind::Other),
            Err(e) => {
                prop_assert_eq!(e.kind(), ErrorKind::OutOfWorkspace);
                // The controller judged the numbers as sent (rounded).
                let sent = parse_pose(&format_pose(&target)).unwrap();
                prop_assert!(!in_range(&[sent.x, sent.y, sent.z, sent.theta.to_degrees()]));
            }
        }
    }

    #[test]
    fn format_and_parse_round_trip(x in -1e4f64..1e4, y in -1e4f64..1e4, z in -1e4f64..1e4, t in -7.0f64..7.0) {
        let p = parse_pose(&format_pose(&WorldPose::new(x, y, z, t))).unwrap();
        prop_assert!((p.x - x).abs() <= 5e-5 && (p.theta - t).abs() < 1e-7);
    }

    #[test]
    fn parse_pose_never_panics(s in "\\PC{0,40}") {
        let _ = parse_pose(&s);
    }
}

/// Canned controller replies in, commands out.
struct Scripted {
    replies: std::io::Cursor<Vec<u8>>,
    sent: Vec<u8>,
}

impl Read for Scripted {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.replies.read(buf)
    }
}

impl Write for Scripted {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.sent.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn scripted(replies: &[u8]) -> LineArm<Scripted> {
    LineArm::new(Scripted {
        replies: std::io::Cursor::new(replies.to_vec()),
        sent: Vec::new(),
    })
}

#[test]
fn only_err_followed_by_a_space_or_nothing_is_an_error_reply() {
    let mut arm = scripted(b"ERRATIC\nERR\nERR RANGE too far\nERR  FAULT two spaces\n");
    // "ERRATIC" is not an ERR reply: it is simply not the OK a MOVE expects.
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert!(
        matches!(&e, LineArmError::Protocol(m) if m.contains("ERRATIC")),
        "{e:?}"
    );
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert!(matches!(e, LineArmError::Protocol(_)), "{e:?}");
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfWorkspace);
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Fault, "{e:?}");
}

#[test]
fn a_too_long_reply_is_refused_and_the_next_reply_is_read_in_step() {
    let mut replies = b"POS ".to_vec();
    replies.extend(std::iter::repeat_n(
        b'1',
        2 * vgr_drivers::line::MAX_LINE as usize,
    ));
    replies.extend_from_slice(b"\nOK\n");
    let mut arm = scripted(&replies);
    assert!(matches!(arm.pose(), Err(LineArmError::Protocol(_))));
    // The rest of the long line was discarded: the MOVE gets its own OK.
    arm.move_to(WorldPose::new(0.0, 0.0, 100.0, 0.0)).unwrap();
}

#[test]
fn a_command_with_a_line_break_is_refused_before_anything_is_sent() {
    let mut arm = scripted(b"OK\nOK\n");
    for bad in ["MOVE 1 2 3 4\nMOVE 5 6 7 8", "WHERE\r"] {
        let e = arm.transact(bad).unwrap_err();
        assert!(matches!(e, LineArmError::Protocol(_)), "{e:?}");
    }
    assert!(arm.into_inner().sent.is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever bytes the controller sends back, the driver returns a value
    /// or a typed error, and only a reply line reading `OK` lets a MOVE succeed.
    #[test]
    fn any_reply_bytes_give_a_result_not_a_panic(
        prefix in prop::sample::select(vec!["", "OK\n", "OK \r\n", "POS 1 2 3 4\n", "ERR RANGE x\n", "ERR\n"]),
        tail in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let mut replies = prefix.as_bytes().to_vec();
        replies.extend(tail);
        let mut arm = scripted(&replies);
        let first_line = replies.split(|&b| b == b'\n').next().unwrap_or(&[]);
        let is_ok_line = replies.contains(&b'\n') && String::from_utf8_lossy(first_line).trim_end() == "OK";
        let moved = arm.move_to(WorldPose::new(1.0, 2.0, 3.0, 0.0));
        prop_assert_eq!(moved.is_ok(), is_ok_line, "{:?}", moved);
        let _ = arm.pose();
        let _ = arm.pose();
    }
}
