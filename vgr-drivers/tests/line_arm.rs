//! The line-protocol arm driver against a small controller thread over a
//! loopback TCP socket (127.0.0.1 only).

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use vgr_drivers::line::{
    Deadlines, Framing, LineArm, LineArmError, MAX_LINE, format_pose, parse_pose,
};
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
    /// Answer the first command with 1 KB without a line end every 20 ms,
    /// for 10 s.
    Stream,
    /// Answer the first command with a 256-byte line, 1 byte every 20 ms.
    Trickle,
    /// Answer the first command this many milliseconds late, then the
    /// others at once.
    LateFirst(u64),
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
            // A tagged command `#<n> ...` is answered `#<n> ...`.
            let (tag, line) = match line.strip_prefix('#').and_then(|l| l.split_once(' ')) {
                Some((n, rest)) => (format!("#{n} "), rest.to_string()),
                None => (String::new(), line),
            };
            let first = count == 0;
            let reply = match mode {
                Mode::Silent => continue,
                Mode::Garbage => "WHAT?".to_string(),
                Mode::Stream if first => {
                    let start = Instant::now();
                    while start.elapsed() < Duration::from_secs(10)
                        && writer.write_all(&[b'x'; 1024]).is_ok()
                    {
                        thread::sleep(Duration::from_millis(20));
                    }
                    break;
                }
                Mode::Trickle if first => {
                    for _ in 0..MAX_LINE {
                        if writer.write_all(b"x").is_err() {
                            break;
                        }
                        thread::sleep(Duration::from_millis(20));
                    }
                    "POS 0 0 0 0".to_string()
                }
                Mode::LateFirst(ms) if first => {
                    thread::sleep(Duration::from_millis(ms));
                    respond(&line, &mut pose, &mut moves, mode)
                }
                _ => respond(&line, &mut pose, &mut moves, mode),
            };
            let reply = format!("{tag}{reply}");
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
    let mut arm = LineArm::new(stream).with_deadlines(Deadlines {
        query: Duration::from_millis(300),
        ..Deadlines::default()
    });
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

/// A controller with canned answers: each command line written releases
/// the next answer's bytes (which may hold any number of lines, or none).
struct Scripted {
    answers: std::collections::VecDeque<Vec<u8>>,
    ready: std::collections::VecDeque<u8>,
    sent: Vec<u8>,
}

impl Read for Scripted {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.ready.read(buf)
    }
}

impl Write for Scripted {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        for _ in buf.iter().filter(|&&b| b == b'\n') {
            let answer = self.answers.pop_front().unwrap_or_default();
            self.ready.extend(answer);
        }
        self.sent.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn scripted(answers: &[&[u8]]) -> LineArm<Scripted> {
    LineArm::new(Scripted {
        answers: answers.iter().map(|a| a.to_vec()).collect(),
        ready: Default::default(),
        sent: Vec::new(),
    })
}

fn some_move() -> WorldPose {
    WorldPose::new(0.0, 0.0, 100.0, 0.0)
}

#[test]
fn only_err_followed_by_a_space_or_nothing_is_an_error_reply() {
    let mut arm = scripted(&[
        b"ERRATIC\n",
        b"ERR\n",
        b"ERR RANGE too far\n",
        b"ERR  FAULT two spaces\n",
    ]);
    // "ERRATIC" is not an ERR reply: it is simply not the OK a MOVE expects.
    let e = arm.move_to(some_move()).unwrap_err();
    assert!(
        matches!(&e, LineArmError::Protocol(m) if m.contains("ERRATIC")),
        "{e:?}"
    );
    let e = arm.move_to(some_move()).unwrap_err();
    assert!(matches!(e, LineArmError::Protocol(_)), "{e:?}");
    let e = arm.move_to(some_move()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfWorkspace);
    let e = arm.move_to(some_move()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Fault, "{e:?}");
}

#[test]
fn a_too_long_reply_is_refused_and_the_next_reply_is_read_in_step() {
    let mut long = b"POS ".to_vec();
    long.extend(std::iter::repeat_n(b'1', 2 * MAX_LINE));
    long.push(b'\n');
    let mut arm = scripted(&[&long, b"OK\n"]);
    assert!(matches!(arm.pose(), Err(LineArmError::Protocol(_))));
    // The rest of the long line was discarded: the MOVE gets its own OK.
    arm.move_to(some_move()).unwrap();
}

/// Issue 14, D2: an over-long reply that is not valid UTF-8 in its first
/// 256 bytes was an I/O error that left the rest of the line unread, so the
/// next MOVE read that rest, `OK`, and reported a refused move as done.
#[test]
fn an_over_long_reply_that_is_not_utf8_is_dropped_whole() {
    // 0xFF, 255 × 'A', then "OK" on the same line.
    let mut invalid = vec![0xFF];
    invalid.extend([b'A'; 255]);
    invalid.extend(b"OK\n");
    // A valid two-byte character split across byte 256.
    let mut split = vec![b'A'; 255];
    split.extend("é OK\n".as_bytes());
    for long in [invalid, split] {
        let mut arm = scripted(&[&long, b"ERR RANGE z below table\n", b"OK\n"]);
        let e = arm.move_to(some_move()).unwrap_err();
        assert!(
            matches!(&e, LineArmError::Protocol(m) if m.contains("longer")),
            "{e:?}"
        );
        let e = arm.move_to(some_move()).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::OutOfWorkspace, "{e:?}");
        arm.move_to(some_move()).unwrap();
    }
    // A short reply that is not UTF-8 is a protocol error, and in step.
    let mut arm = scripted(&[b"\xFFOK\n", b"ERR RANGE z\n"]);
    let e = arm.move_to(some_move()).unwrap_err();
    assert!(
        matches!(&e, LineArmError::Protocol(m) if m.contains("UTF-8")),
        "{e:?}"
    );
    assert_eq!(
        arm.move_to(some_move()).unwrap_err().kind(),
        ErrorKind::OutOfWorkspace
    );
}

/// Issue 14, D3: a duplicated reply (`OK\nOK\n`) made the next MOVE read
/// the duplicate and succeed although the controller refused it.
#[test]
fn a_duplicated_reply_is_stale_and_does_not_answer_the_next_command() {
    for framing in [Framing::Plain, Framing::Tagged] {
        let tagged = framing == Framing::Tagged;
        let answers: [&[u8]; 2] = if tagged {
            [b"#1 OK\n#1 OK\n", b"#2 ERR RANGE z below table\n"]
        } else {
            [b"OK\nOK\n", b"ERR RANGE z below table\n"]
        };
        let mut arm = scripted(&answers).with_framing(framing);
        arm.move_to(some_move()).unwrap();
        let e = arm.move_to(some_move()).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::OutOfWorkspace, "{framing:?}: {e:?}");
        assert_eq!(arm.stale_lines(), 1, "{framing:?}");
        let sent = String::from_utf8(arm.into_inner().sent).unwrap();
        let first = sent.lines().next().unwrap();
        assert_eq!(first.starts_with("#1 MOVE "), tagged, "{first}");
    }
}

/// Issue 14, D3: a reply that arrives after its call timed out was read as
/// the answer to the next command.
#[test]
fn a_late_reply_after_a_timeout_does_not_answer_the_next_command() {
    let deadlines = Deadlines {
        query: Duration::from_millis(150),
        motion: Duration::from_millis(150),
    };
    // Plain framing: the late reply is in by the time the next command goes out.
    let (stream, handle) = controller(Mode::LateFirst(300));
    stream
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut arm = LineArm::new(stream).with_deadlines(deadlines);
    let e = arm
        .move_to(WorldPose::new(1.0, 0.0, 100.0, 0.0))
        .unwrap_err();
    assert!(matches!(e, LineArmError::Deadline { .. }), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Timeout);
    thread::sleep(Duration::from_millis(300));
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, -5.0, 0.0))
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfWorkspace, "{e:?}");
    assert_eq!(arm.stale_lines(), 1);
    assert_eq!(arm.pose().unwrap().x, 1.0);
    drop(arm);
    handle.join().unwrap();

    // Tagged framing: the late reply may come at any time, here while the
    // next command is already waiting for its own.
    let (stream, handle) = controller(Mode::LateFirst(300));
    stream
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut arm = LineArm::new(stream)
        .with_deadlines(Deadlines {
            motion: Duration::from_secs(5),
            ..deadlines
        })
        .with_framing(Framing::Tagged);
    let e = arm.pose().unwrap_err();
    assert!(matches!(e, LineArmError::Deadline { .. }), "{e:?}");
    let e = arm
        .move_to(WorldPose::new(0.0, 0.0, -5.0, 0.0))
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfWorkspace, "{e:?}");
    assert_eq!(arm.stale_lines(), 1);
    drop(arm);
    handle.join().unwrap();
}

/// Issue 14, D1: the read timeout bounded each read, not the call, so a
/// controller that kept sending bytes without a line end held a call for as
/// long as it liked (5 s with a 250 ms timeout).
#[test]
fn a_call_ends_by_its_deadline_however_the_bytes_arrive() {
    let read_timeout = Duration::from_millis(250);
    let query = Duration::from_millis(600);
    for mode in [Mode::Stream, Mode::Trickle] {
        let (stream, _handle) = controller(mode);
        stream.set_read_timeout(Some(read_timeout)).unwrap();
        let mut arm = LineArm::new(stream).with_deadlines(Deadlines {
            query,
            ..Deadlines::default()
        });
        let start = Instant::now();
        let e = arm.pose().unwrap_err();
        let took = start.elapsed();
        assert_eq!(e.kind(), ErrorKind::Timeout, "{mode:?}: {e:?}");
        // The documented bound is the deadline plus one read timeout; the
        // rest is slack for a loaded machine, far below the 5 s of D1.
        assert!(
            took < query + read_timeout + Duration::from_millis(750),
            "{mode:?}: {took:?}"
        );
    }
}

#[test]
fn a_move_slower_than_the_read_timeout_is_waited_for() {
    let (stream, handle) = controller(Mode::LateFirst(400));
    stream
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut arm = LineArm::new(stream);
    arm.move_to(WorldPose::new(3.0, 0.0, 100.0, 0.0)).unwrap();
    assert_eq!(arm.pose().unwrap().x, 3.0);
    drop(arm);
    handle.join().unwrap();
}

#[test]
fn a_command_with_a_line_break_is_refused_before_anything_is_sent() {
    let mut arm = scripted(&[b"OK\n", b"OK\n"]);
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
        tagged in any::<bool>(),
    ) {
        let mut answer = prefix.as_bytes().to_vec();
        answer.extend(tail);
        let framing = if tagged { Framing::Tagged } else { Framing::Plain };
        let mut arm = scripted(&[&answer, &answer, &answer]).with_framing(framing);
        let first_line = answer.split(|&b| b == b'\n').next().unwrap_or(&[]);
        let is_ok_line = !tagged && answer.contains(&b'\n') && String::from_utf8_lossy(first_line).trim_end() == "OK";
        let moved = arm.move_to(WorldPose::new(1.0, 2.0, 3.0, 0.0));
        prop_assert_eq!(moved.is_ok(), is_ok_line, "{:?}", moved);
        let _ = arm.pose();
        let _ = arm.pose();
    }
}
