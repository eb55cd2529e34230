//! The serial link end to end, without hardware: a [`LineArm`] on one end of
//! a pseudo-terminal pair configured like the thesis' link (9600 baud, 8N1),
//! a controller thread on the other end that moves a simulated tool and
//! refuses what a real controller refuses.

#![cfg(all(unix, feature = "serial"))]
// Test helpers unwrap: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader, Write};
use std::thread;
use std::time::Duration;

use vgr_drivers::line::{Deadlines, LineArm};
use vgr_drivers::serial::serialport::{
    DataBits, FlowControl, Parity, SerialPort, StopBits, TTYPort,
};
use vgr_drivers::serial::{THESIS_BAUD, configure};
use vgr_hal::{Arm, Error as _, ErrorKind, WorldPose};

/// The controller's client program: one reply line per command line, in
/// tenths of a millimetre of its own, workspace z ∈ [0, 300] mm. Ends when
/// the host closes its end; returns the commands it answered.
fn controller(port: TTYPort) -> thread::JoinHandle<Vec<String>> {
    thread::spawn(move || {
        let mut writer = port.try_clone_native().unwrap();
        let mut reader = BufReader::new(port);
        let mut pose = [0.0f64, 0.0, 200.0, 0.0];
        let mut log = Vec::new();
        loop {
            let mut line = String::new();
            match reader.read_line(&mut line) {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
            let command = line.trim_end().to_string();
            let mut words = command.split_ascii_whitespace();
            let reply = match words.next() {
                Some("WHERE") => format!("POS {} {} {} {}", pose[0], pose[1], pose[2], pose[3]),
                Some("MOVE") => {
                    let v: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
                    if v.len() != 4 {
                        "ERR SYNTAX expected 4 numbers".to_string()
                    } else if !(0.0..=300.0).contains(&v[2]) {
                        "ERR RANGE z outside 0..300".to_string()
                    } else {
                        pose.copy_from_slice(&v);
                        "OK".to_string()
                    }
                }
                _ => "ERR SYNTAX unknown command".to_string(),
            };
            log.push(command);
            if writer.write_all(format!("{reply}\r\n").as_bytes()).is_err() {
                break;
            }
        }
        log
    })
}

#[test]
fn line_arm_over_a_pseudo_terminal_at_9600_8n1() {
    let (mut host, mut device) = TTYPort::pair().unwrap();
    for port in [&mut host, &mut device] {
        configure(port, THESIS_BAUD, Duration::from_secs(5)).unwrap();
    }
    // The line settings took.
    assert_eq!(host.baud_rate().unwrap(), 9600);
    assert_eq!(host.data_bits().unwrap(), DataBits::Eight);
    assert_eq!(host.parity().unwrap(), Parity::None);
    assert_eq!(host.stop_bits().unwrap(), StopBits::One);
    assert_eq!(host.flow_control().unwrap(), FlowControl::None);

    let handle = controller(device);
    let mut arm = LineArm::new(host);
    assert_eq!(arm.pose().unwrap(), WorldPose::new(0.0, 0.0, 200.0, 0.0));
    let target = WorldPose::new(25.0, -20.0, 60.0, -0.5);
    arm.move_to(target).unwrap();
    let back = arm.pose().unwrap();
    assert!((back.x - 25.0).abs() < 1e-9 && (back.z - 60.0).abs() < 1e-9);
    assert!((back.theta + 0.5).abs() < 1e-6, "{}", back.theta);
    // A refused move is out of workspace, and the tool stays where it was.
    let refused = arm
        .move_to(WorldPose::new(0.0, 0.0, -10.0, 0.0))
        .unwrap_err();
    assert_eq!(refused.kind(), ErrorKind::OutOfWorkspace, "{refused}");
    assert_eq!(arm.pose().unwrap(), back);
    drop(arm);
    let log = handle.join().unwrap();
    assert_eq!(log.len(), 5);
    assert!(
        log[1].starts_with("MOVE 25.0000 -20.0000 60.0000 -28.64"),
        "{log:?}"
    );
}

#[test]
fn a_silent_controller_is_a_timeout() {
    let (mut host, mut device) = TTYPort::pair().unwrap();
    configure(&mut host, THESIS_BAUD, Duration::from_millis(200)).unwrap();
    configure(&mut device, THESIS_BAUD, Duration::from_secs(5)).unwrap();
    let mut arm = LineArm::new(host).with_deadlines(Deadlines {
        query: Duration::from_millis(500),
        ..Deadlines::default()
    });
    let err = arm.pose().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Timeout, "{err}");
    drop(device);
}
