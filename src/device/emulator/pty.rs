//! A pseudo-terminal pair: the emulator holds the master, the driver opens
//! the slave's path (`/dev/pts/N`) through `serialport` exactly as it opens
//! a URG's `/dev/ttyACM0`.

use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd};
use std::time::Duration;

/// The master side of a pty.
pub struct PtyMaster {
    file: File,
    /// The slave's path, for the driver.
    pub slave_path: String,
}

impl PtyMaster {
    /// Opens a new pty pair.
    pub fn open() -> std::io::Result<PtyMaster> {
        // SAFETY: plain libc calls on a descriptor we own; every result is checked.
        unsafe {
            let fd = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
            if fd < 0 {
                return Err(std::io::Error::last_os_error());
            }
            let file = File::from_raw_fd(fd);
            if libc::grantpt(fd) != 0 || libc::unlockpt(fd) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            let mut name = [0 as libc::c_char; 128];
            if libc::ptsname_r(fd, name.as_mut_ptr(), name.len()) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            let slave_path = std::ffi::CStr::from_ptr(name.as_ptr())
                .to_string_lossy()
                .into_owned();
            // Raw mode on the slave side, so nothing is echoed or translated
            // before the driver opens it (serialport sets raw mode again).
            let slave = libc::open(name.as_ptr(), libc::O_RDWR | libc::O_NOCTTY);
            if slave >= 0 {
                let mut t: libc::termios = std::mem::zeroed();
                if libc::tcgetattr(slave, &mut t) == 0 {
                    libc::cfmakeraw(&mut t);
                    libc::tcsetattr(slave, libc::TCSANOW, &t);
                }
                libc::close(slave);
            }
            Ok(PtyMaster { file, slave_path })
        }
    }

    /// Waits up to `timeout` for bytes; `Ok(0)` when none came. A slave
    /// that nobody holds open reads as "no bytes" (the driver may reopen it).
    pub fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
        let mut pfd = libc::pollfd {
            fd: self.file.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = timeout.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: one pollfd of a descriptor we own.
        let n = unsafe { libc::poll(&mut pfd, 1, ms) };
        if n < 0 {
            return Err(std::io::Error::last_os_error());
        }
        if n == 0 {
            return Ok(0);
        }
        if pfd.revents & libc::POLLIN == 0 {
            // POLLHUP: no slave open right now.
            std::thread::sleep(timeout);
            return Ok(0);
        }
        match self.file.read(buf) {
            Ok(n) => Ok(n),
            // EIO: the slave was closed between poll and read.
            Err(e) if e.raw_os_error() == Some(libc::EIO) => Ok(0),
            Err(e) => Err(e),
        }
    }

    pub fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.file.write_all(bytes)
    }
}
