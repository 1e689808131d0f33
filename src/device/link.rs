//! Byte links to a device: TCP (SICK, Ethernet URGs) and serial (USB
//! CDC-ACM URGs, through the `serialport` crate built without libudev), each
//! with a read timeout, so that a device that never answers gives a clear
//! timeout instead of a hung thread.

use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use super::url::DeviceUrl;
use super::DeviceError;

/// How long to wait for what.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeouts {
    /// TCP connect / serial open.
    pub connect: Duration,
    /// A reply to a command.
    pub reply: Duration,
    /// The next streamed scan (a device that stops sending is reconnected after this).
    pub stream: Duration,
}

impl Default for Timeouts {
    fn default() -> Self {
        Timeouts {
            connect: Duration::from_secs(3),
            reply: Duration::from_secs(2),
            stream: Duration::from_secs(2),
        }
    }
}

/// A bidirectional byte stream whose reads give up after a timeout.
pub trait Link: Read + Write + Send {
    /// Sets how long one `read` may block (`Ok(0)` or `TimedOut`/`WouldBlock` after it).
    fn set_read_timeout(&mut self, timeout: Duration) -> std::io::Result<()>;
}

impl Link for TcpStream {
    fn set_read_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        TcpStream::set_read_timeout(self, Some(timeout.max(Duration::from_millis(1))))
    }
}

/// A serial port as a link.
pub struct SerialLink(Box<dyn serialport::SerialPort>);

impl Read for SerialLink {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf)
    }
}

impl Write for SerialLink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

impl Link for SerialLink {
    fn set_read_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.0
            .set_timeout(timeout.max(Duration::from_millis(1)))
            .map_err(std::io::Error::other)
    }
}

/// Is `e` a read that merely timed out?
pub fn is_timeout(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
    )
}

/// Connects to `url`.
pub fn open(url: &DeviceUrl, timeouts: &Timeouts) -> Result<Box<dyn Link>, DeviceError> {
    let connect_error = |message: String| DeviceError::Connect {
        url: url.to_string(),
        message,
    };
    match url {
        DeviceUrl::Sick { host, port, .. } | DeviceUrl::HokuyoTcp { host, port } => {
            let addrs: Vec<_> = (host.as_str(), *port)
                .to_socket_addrs()
                .map_err(|e| connect_error(format!("cannot resolve {host}: {e}")))?
                .collect();
            let mut last = format!("{host} resolves to no address");
            for addr in addrs {
                match TcpStream::connect_timeout(&addr, timeouts.connect) {
                    Ok(stream) => {
                        stream.set_nodelay(true).ok();
                        let mut stream = stream;
                        Link::set_read_timeout(&mut stream, timeouts.reply)
                            .map_err(|e| connect_error(e.to_string()))?;
                        return Ok(Box::new(stream));
                    }
                    Err(e) if is_timeout(&e) => {
                        last = format!(
                            "{addr}: no answer within {:.1} s (is the lidar powered and on this network?)",
                            timeouts.connect.as_secs_f64()
                        )
                    }
                    Err(e) => last = format!("{addr}: {e}"),
                }
            }
            Err(connect_error(last))
        }
        DeviceUrl::HokuyoSerial { path, baud } => {
            let port = serialport::new(path.as_str(), *baud)
                .timeout(timeouts.reply)
                .open()
                .map_err(|e| {
                    connect_error(format!(
                        "{e} (is the URG plugged in, and may this user open {path}? On Linux: the dialout group)"
                    ))
                })?;
            Ok(Box::new(SerialLink(port)))
        }
    }
}

/// Serial ports this machine has, for the GUI's list (`/dev/ttyACM*` first).
pub fn serial_ports() -> Vec<String> {
    let mut ports: Vec<String> = serialport::available_ports()
        .map(|ports| ports.into_iter().map(|p| p.port_name).collect())
        .unwrap_or_default();
    ports.sort_by_key(|p| (!p.contains("ACM"), !p.contains("USB"), p.clone()));
    ports.dedup();
    ports
}

/// Why a read gave no bytes.
#[derive(Debug)]
pub enum ReadEnd {
    /// The deadline passed.
    TimedOut,
    /// The peer closed the connection (or the serial device went away).
    Closed,
    Failed(std::io::Error),
}

impl ReadEnd {
    /// The error a driver reports for it; `what` names what was awaited.
    pub fn into_error(self, url: &str, what: &str, timeout: Duration, hint: &str) -> DeviceError {
        match self {
            ReadEnd::TimedOut => DeviceError::Timeout {
                url: url.to_string(),
                what: what.to_string(),
                timeout,
                hint: hint.to_string(),
            },
            ReadEnd::Closed => DeviceError::Lost {
                url: url.to_string(),
                message: format!("closed by the device while waiting for {what}"),
            },
            ReadEnd::Failed(e) => DeviceError::Lost {
                url: url.to_string(),
                message: format!("{e} while waiting for {what}"),
            },
        }
    }
}

/// Reads once from `link` into `chunk`, waiting at most until `deadline`.
/// Returns the number of bytes read (never 0: a closed link is `Closed`).
pub fn read_until(
    link: &mut dyn Link,
    chunk: &mut [u8],
    deadline: Instant,
) -> Result<usize, ReadEnd> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(ReadEnd::TimedOut);
        }
        link.set_read_timeout(left).map_err(ReadEnd::Failed)?;
        match link.read(chunk) {
            Ok(0) => return Err(ReadEnd::Closed),
            Ok(n) => return Ok(n),
            Err(e) if is_timeout(&e) || e.kind() == std::io::ErrorKind::Interrupted => continue,
            // A serial device unplugged reads as EIO or "broken pipe".
            Err(e) => return Err(ReadEnd::Failed(e)),
        }
    }
}
