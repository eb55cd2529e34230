//! The serial transport (feature `serial`): a [`LineArm`] on a serial port,
//! set up the way the thesis drove its CRS C-500 controller (9600 baud, 8
//! data bits, no parity, one stop bit, no flow control).
//!
//! ```no_run
//! use vgr_drivers::serial::{SerialSettings, open_line_arm};
//! use vgr_hal::Arm;
//!
//! let mut arm = open_line_arm(&SerialSettings::new("/dev/ttyUSB0"))?;
//! println!("the controller says the tool is at {:?}", arm.pose()?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The port is opened with `serialport`'s native type, so on Unix the
//! driver also runs over a pseudo-terminal ([`serialport::TTYPort::pair`]),
//! which is how `tests/serial_pty.rs` tests the whole link against a
//! controller thread without hardware.

use std::time::Duration;

pub use serialport;
use serialport::{DataBits, FlowControl, Parity, SerialPort, StopBits};
use thiserror::Error;

use crate::line::LineArm;

/// The thesis' line speed, baud.
pub const THESIS_BAUD: u32 = 9600;

/// How to open and configure the port.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialSettings {
    /// The device (`/dev/ttyUSB0`, `/dev/ttyS0`, `COM3`).
    pub path: String,
    /// Line speed. Default [`THESIS_BAUD`].
    pub baud: u32,
    /// How long one read of the port waits: the driver's polling period.
    /// A call's own limit is its [`Deadlines`](crate::line::Deadlines)
    /// entry, which it may overrun by at most this. Default 100 ms.
    pub timeout: Duration,
}

impl SerialSettings {
    /// 9600 baud, 8N1, no flow control, a 100 ms read timeout on `path`.
    pub fn new(path: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            baud: THESIS_BAUD,
            timeout: Duration::from_millis(100),
        }
    }
}

/// Opening or configuring the port failed.
#[derive(Debug, Error)]
#[error("serial port {path}: {source}")]
pub struct SerialError {
    /// The port.
    pub path: String,
    /// What `serialport` reported.
    #[source]
    pub source: serialport::Error,
}

/// The native port type of this platform.
#[cfg(unix)]
pub type NativePort = serialport::TTYPort;
/// The native port type of this platform.
#[cfg(windows)]
pub type NativePort = serialport::COMPort;

/// Opens `settings.path` as 8N1 without flow control and wraps it in a
/// [`LineArm`].
pub fn open_line_arm(settings: &SerialSettings) -> Result<LineArm<NativePort>, SerialError> {
    let port = serialport::new(&settings.path, settings.baud)
        .data_bits(DataBits::Eight)
        .parity(Parity::None)
        .stop_bits(StopBits::One)
        .flow_control(FlowControl::None)
        .timeout(settings.timeout)
        .open_native()
        .map_err(|source| SerialError {
            path: settings.path.clone(),
            source,
        })?;
    Ok(LineArm::new(port))
}

/// Sets an already open port to `baud`, 8N1, no flow control and `timeout`
/// (for ports opened another way, such as one end of a pseudo-terminal pair).
pub fn configure(
    port: &mut dyn SerialPort,
    baud: u32,
    timeout: Duration,
) -> Result<(), serialport::Error> {
    port.set_baud_rate(baud)?;
    port.set_data_bits(DataBits::Eight)?;
    port.set_parity(Parity::None)?;
    port.set_stop_bits(StopBits::One)?;
    port.set_flow_control(FlowControl::None)?;
    port.set_timeout(timeout)?;
    Ok(())
}
