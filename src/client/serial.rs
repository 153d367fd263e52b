//! Opening a serial port (a real robot's `/dev/ttyUSB0` or the emulator's pty link) the way the
//! Khepera wants it: 8 data bits, no parity, 2 stop bits, no flow control, raw, with a timeout.

use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use khepera_protocol::command::BAUD_RATES;
use serialport::{DataBits, FlowControl, Parity, SerialPort, StopBits, TTYPort};
use thiserror::Error;

use super::engine::ClientConfig;
use super::error::ClientError;
use super::sync::Client;
use super::transport::{map_read, Transport};

/// Why a serial port could not be opened, phrased for the user.
#[derive(Debug, Error)]
pub enum OpenError {
    /// Not one of the serial-protocol rates.
    #[error(
        "{baud} baud is not a Khepera serial-protocol rate: use 9600 (mode 1), 19200 (2), \
         38400 (3), 57600 (8) or 115200 (9)"
    )]
    BadBaud {
        /// The rate asked for.
        baud: u32,
    },
    /// The device does not exist.
    #[error(
        "{path}: no such serial port (is the cable plugged in? `khepera ports` lists ports; the \
         emulator prints its pty path on its first line)"
    )]
    NotFound {
        /// The path.
        path: String,
    },
    /// The user may not open it.
    #[error(
        "{path}: permission denied: add yourself to the dialout group \
         (`sudo usermod -aG dialout $USER`, then log in again)"
    )]
    PermissionDenied {
        /// The path.
        path: String,
    },
    /// Another program holds it.
    #[error(
        "{path}: the port is busy: another program (a console, a bridge, ModemManager) has it open"
    )]
    Busy {
        /// The path.
        path: String,
    },
    /// The path is not a terminal device (a regular file, `/dev/null`, a directory).
    #[error(
        "{path} is not a terminal: give a serial port (/dev/ttyUSB0), the emulator's pty or its \
         --link path, `tcp:HOST:PORT` or `replay:LOGFILE`"
    )]
    NotATerminal {
        /// The path.
        path: String,
    },
    /// Anything else.
    #[error("{path}: cannot open the serial port: {message}")]
    Other {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The port opened, but the initial flush failed.
    #[error(transparent)]
    Client(#[from] ClientError),
}

pub(crate) fn classify_open_error(path: &str, err: serialport::Error) -> OpenError {
    let path = path.to_string();
    let message = err.description.clone();
    match err.kind {
        // serialport reports EBUSY (another opener holds TIOCEXCL) as NoDevice.
        serialport::ErrorKind::NoDevice if !message.contains("No such") => OpenError::Busy { path },
        serialport::ErrorKind::NoDevice => OpenError::NotFound { path },
        serialport::ErrorKind::Io(io::ErrorKind::NotFound) => OpenError::NotFound { path },
        serialport::ErrorKind::Io(io::ErrorKind::PermissionDenied) => {
            OpenError::PermissionDenied { path }
        }
        _ if message.contains("ermission denied") => OpenError::PermissionDenied { path },
        _ if message.contains("busy") || message.contains("Resource temporarily") => {
            OpenError::Busy { path }
        }
        _ if message.contains("No such file") => OpenError::NotFound { path },
        // ENOTTY: the terminal ioctls failed on something that is not a terminal.
        _ if message.contains("Not a typewriter") || message.contains("Inappropriate ioctl") => {
            OpenError::NotATerminal { path }
        }
        _ => OpenError::Other { path, message },
    }
}

/// Opens `path` at `baud`, 8N2, raw, no flow control, exclusive.
pub fn open_port(path: &Path, baud: u32) -> Result<TTYPort, OpenError> {
    let name = path.to_string_lossy().into_owned();
    if !BAUD_RATES.contains(&baud) {
        return Err(OpenError::BadBaud { baud });
    }
    serialport::new(name.clone(), baud)
        .data_bits(DataBits::Eight)
        .parity(Parity::None)
        .stop_bits(StopBits::Two)
        .flow_control(FlowControl::None)
        .timeout(Duration::from_millis(100))
        .open_native()
        .map_err(|e| classify_open_error(&name, e))
}

/// A serial port that remembers its path, so that it can be reopened after the cable (or the
/// emulator) comes back.
#[derive(Debug)]
pub struct SerialTransport {
    path: PathBuf,
    baud: u32,
    port: Option<TTYPort>,
    /// How long [`Transport::reconnect`] keeps trying to reopen the port.
    pub reconnect_for: Duration,
    /// A reconnect already spent `reconnect_for` in vain: later ones try once, so the whole
    /// client gives up after `reconnect_for`, not once per command that follows.
    gave_up: bool,
}

impl SerialTransport {
    /// Opens the port (see [`open_port`]).
    pub fn open(path: impl AsRef<Path>, baud: u32) -> Result<SerialTransport, OpenError> {
        let path = path.as_ref().to_path_buf();
        let port = open_port(&path, baud)?;
        Ok(SerialTransport {
            path,
            baud,
            port: Some(port),
            reconnect_for: Duration::from_secs(10),
            gave_up: false,
        })
    }

    /// The path the port was opened on.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn port(&mut self) -> io::Result<&mut TTYPort> {
        self.port
            .as_mut()
            .ok_or_else(|| io::Error::new(io::ErrorKind::NotConnected, "the serial port is closed"))
    }

    fn fail<T>(&mut self, err: io::Error) -> io::Result<T> {
        self.port = None;
        Err(err)
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        let result = self.port()?.send(bytes);
        match result {
            Err(e) => self.fail(e),
            ok => ok,
        }
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let port = self.port()?;
        let result = port
            .set_timeout(timeout.max(Duration::from_millis(1)))
            .map_err(io::Error::from)
            .and_then(|()| map_read(io::Read::read(port, buf)));
        match result {
            Err(e) => self.fail(e),
            ok => ok,
        }
    }

    fn reconnect(&mut self) -> io::Result<()> {
        self.port = None;
        let end = Instant::now()
            + if self.gave_up {
                Duration::ZERO
            } else {
                self.reconnect_for
            };
        loop {
            match open_port(&self.path, self.baud) {
                Ok(port) => {
                    self.port = Some(port);
                    self.gave_up = false;
                    return Ok(());
                }
                Err(e) if Instant::now() >= end => {
                    self.gave_up = true;
                    return Err(io::Error::new(io::ErrorKind::NotConnected, e.to_string()));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(200)),
            }
        }
    }

    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        SerialPort::set_baud_rate(self.port()?, baud).map_err(io::Error::from)?;
        self.baud = baud;
        Ok(())
    }
}

/// Opens a client on a serial port: the port at `baud` (8N2), then the initial flush.
/// `config.baud` is set to `baud`.
pub fn open_serial(
    path: impl AsRef<Path>,
    baud: u32,
    mut config: ClientConfig,
) -> Result<Client<SerialTransport>, OpenError> {
    let transport = SerialTransport::open(path, baud)?;
    config.baud = baud;
    Ok(Client::new(transport, config)?)
}
