//! The serial device of the HITL link: a flight controller's USB port (CDC ACM,
//! `/dev/ttyACM0`) or a UART adapter on its TELEM port (`/dev/ttyUSB0`), bytes only, as the
//! sockets of [`super::transport`] are.
//!
//! May use: nothing else in the crate.
//!
//! Opening ([`SerialDevice::open`]): `O_RDWR | O_NOCTTY | O_NONBLOCK` (the device never
//! becomes the process's controlling terminal, so a hang-up sends no SIGHUP); exclusive, with
//! an advisory `flock` (what pyserial's `exclusive=True` takes; a second sixdof or a tool that
//! locks gets "busy") and `TIOCEXCL` (a further `open` by anyone but root fails with EBUSY);
//! raw mode (termios `cfmakeraw`: no echo, no line editing, no CR/LF translation, 8 data
//! bits, no parity), one stop bit, no flow control, `CLOCAL | CREAD`, `VMIN = VTIME = 0`, at
//! one of the rates of [`BAUD_RATES`] (PX4's `SER_TELn_BAUD` values: 57600 to 921600 and up;
//! a USB CDC port ignores the rate); then the kernel's queues are flushed of anything from
//! before. Every failure names the device and the OS error.
//!
//! Reading waits with `ppoll` (nanosecond timeout, so the pacing of the HITL link is not
//! rounded to milliseconds). A hang-up (`POLLHUP`, `EIO`, end of file: the USB cable pulled,
//! the other end of a pseudo-terminal closed) is [`SerialEvent::Gone`]; the port
//! ([`SerialPort`]) then tries to open the same path again every [`REOPEN_PERIOD`] and says
//! [`SerialEvent::Back`] when it can. Writing never blocks: what the driver's queue does not
//! take now waits in a buffer of its own and goes first next time, so a frame is never cut;
//! while that buffer is not empty, new bytes are refused ([`SerialDevice::send`] returns
//! false) rather than queued behind stale ones: a sensor message that cannot go now is worth
//! nothing later.
//!
//! [`openpty`] makes a pseudo-terminal pair: its slave is a serial device as far as this
//! module can tell (what the HITL tests open in place of a board).

use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The baud rates a device may be opened at (the termios rates Linux defines from 9600 up;
/// PX4's `SER_TELn_BAUD` offers 57600, 115200, 230400, 460800, 500000, 921600, 1000000,
/// 1500000 and 3000000 among them).
pub const BAUD_RATES: &[u32] = &[
    9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1152000,
    1500000, 2000000, 2500000, 3000000,
];

/// The default rate: what PX4's HITL documentation runs jMAVSim at (`-b 921600`).
pub const DEFAULT_BAUD: u32 = 921600;

/// How often a device that went away is looked for again.
pub const REOPEN_PERIOD: Duration = Duration::from_millis(250);

/// The output the driver may hold before new bytes are refused; a frame's remainder is
/// always kept.
const PENDING_CAPACITY: usize = 8192;

/// `baud` if the device can be opened at it, else what it can be.
pub fn check_baud(baud: u32) -> Result<u32, String> {
    if BAUD_RATES.contains(&baud) {
        Ok(baud)
    } else {
        let rates: Vec<String> = BAUD_RATES.iter().map(u32::to_string).collect();
        Err(format!(
            "{baud} is not a baud rate a serial device takes; one of {}",
            rates.join(", ")
        ))
    }
}

/// Parse `--baud`: a number, one of [`BAUD_RATES`].
pub fn parse_baud(s: &str) -> Result<u32, String> {
    let baud = s
        .trim()
        .parse::<u32>()
        .map_err(|e| format!("`{s}`: not a baud rate ({e})"))?;
    check_baud(baud)
}

/// What one wait on a serial port brought.
#[derive(Debug, PartialEq, Eq)]
pub enum SerialEvent {
    /// Bytes in the buffer.
    Bytes(usize),
    /// The device went away (why).
    Gone(String),
    /// The device is open again after it went away.
    Back,
    /// Nothing before the timeout.
    Idle,
}

/// A serial device by its path: open, or away and looked for again (module documentation).
#[derive(Debug)]
pub struct SerialPort {
    path: PathBuf,
    baud: u32,
    device: Option<SerialDevice>,
    next_try: Instant,
    /// The last reason an attempt to open failed (for the log at debug level).
    last_failure: String,
}

impl SerialPort {
    /// Open `path` at `baud`; the error names the device and the OS error.
    pub fn open(path: &Path, baud: u32) -> io::Result<SerialPort> {
        let device = SerialDevice::open(path, baud)?;
        Ok(SerialPort {
            path: path.to_path_buf(),
            baud,
            device: Some(device),
            next_try: Instant::now(),
            last_failure: String::new(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn baud(&self) -> u32 {
        self.baud
    }

    /// Whether the device is open now.
    pub fn is_open(&self) -> bool {
        self.device.is_some()
    }

    /// Wait at most `wait` for bytes (into `buf`); while the device is away, look for it
    /// when due and sleep otherwise.
    pub fn wait(&mut self, wait: Duration, buf: &mut [u8]) -> SerialEvent {
        if let Some(d) = &mut self.device {
            return match d.wait_and_read(wait, buf) {
                Ok(0) => SerialEvent::Idle,
                Ok(n) => SerialEvent::Bytes(n),
                Err(why) => self.lose(why),
            };
        }
        let now = Instant::now();
        if now >= self.next_try {
            match SerialDevice::open(&self.path, self.baud) {
                Ok(d) => {
                    self.device = Some(d);
                    self.last_failure.clear();
                    return SerialEvent::Back;
                }
                Err(e) => {
                    let e = e.to_string();
                    if e != self.last_failure {
                        tracing::debug!("{e}");
                        self.last_failure = e;
                    }
                    self.next_try = now + REOPEN_PERIOD;
                }
            }
        }
        std::thread::sleep(wait.min(self.next_try.saturating_duration_since(now)));
        SerialEvent::Idle
    }

    /// Send `bytes`; false when the device's output is full and they were dropped whole.
    /// A device that fails goes away ([`SerialEvent::Gone`] with the reason in `Err`).
    pub fn send(&mut self, bytes: &[u8]) -> Result<bool, String> {
        let Some(d) = &mut self.device else {
            return Ok(false);
        };
        match d.send(bytes) {
            Ok(sent) => Ok(sent),
            Err(e) => {
                let why = format!("write error: {e}");
                self.lose(why.clone());
                Err(why)
            }
        }
    }

    /// The device went away: close it, look for it again after [`REOPEN_PERIOD`].
    fn lose(&mut self, why: String) -> SerialEvent {
        self.device = None;
        self.next_try = Instant::now() + REOPEN_PERIOD;
        SerialEvent::Gone(why)
    }
}

#[cfg(target_os = "linux")]
pub use device::{SerialDevice, openpty};

#[cfg(not(target_os = "linux"))]
pub use unsupported::SerialDevice;

#[cfg(target_os = "linux")]
mod device {
    use super::PENDING_CAPACITY;
    use std::io;
    use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;
    use std::time::Duration;

    /// An open serial device (module documentation).
    #[derive(Debug)]
    pub struct SerialDevice {
        fd: OwnedFd,
        /// Output the driver did not take yet (the rest of a frame).
        pending: Vec<u8>,
    }

    /// The termios speed of `baud`.
    fn speed(baud: u32) -> Option<libc::speed_t> {
        Some(match baud {
            9600 => libc::B9600,
            19200 => libc::B19200,
            38400 => libc::B38400,
            57600 => libc::B57600,
            115200 => libc::B115200,
            230400 => libc::B230400,
            460800 => libc::B460800,
            500000 => libc::B500000,
            576000 => libc::B576000,
            921600 => libc::B921600,
            1000000 => libc::B1000000,
            1152000 => libc::B1152000,
            1500000 => libc::B1500000,
            2000000 => libc::B2000000,
            2500000 => libc::B2500000,
            3000000 => libc::B3000000,
            _ => return None,
        })
    }

    /// A pseudo-terminal pair: the master (what plays the flight controller: a stand-in,
    /// a bridge to another simulator) and the slave's path (what `--serial` opens).
    pub fn openpty() -> io::Result<(OwnedFd, std::path::PathBuf)> {
        let (mut master, mut slave) = (0, 0);
        let mut name = [0 as libc::c_char; 64];
        // SAFETY: openpty writes two descriptors and the slave's name (64 bytes is more
        // than the kernel's pty names need).
        let r = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                name.as_mut_ptr(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        if r != 0 {
            return Err(io::Error::last_os_error());
        }
        // SAFETY: both descriptors were just opened and are owned by nothing else; the
        // slave is closed (whoever plays the plant opens it by its path).
        let (master, _slave) =
            unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        // SAFETY: NUL-terminated by openpty.
        let name = unsafe { std::ffi::CStr::from_ptr(name.as_ptr()) };
        let path = std::path::PathBuf::from(std::ffi::OsStr::from_bytes(name.to_bytes()));
        Ok((master, path))
    }

    /// `what` failed on `path`: the OS error, with the device named.
    fn failed(path: &Path, what: &str, e: io::Error) -> io::Error {
        io::Error::new(
            e.kind(),
            format!("serial device {}: {what}: {e}", path.display()),
        )
    }

    impl SerialDevice {
        /// Open `path` at `baud` (module documentation).
        pub fn open(path: &Path, baud: u32) -> io::Result<SerialDevice> {
            let Some(speed) = speed(baud) else {
                let why = super::check_baud(baud).err().unwrap_or_default();
                return Err(io::Error::new(io::ErrorKind::InvalidInput, why));
            };
            let c_path = std::ffi::CString::new(path.as_os_str().as_bytes()).map_err(|_| {
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("serial device {}: a NUL byte in the path", path.display()),
                )
            })?;
            let flags = libc::O_RDWR | libc::O_NOCTTY | libc::O_NONBLOCK | libc::O_CLOEXEC;
            // SAFETY: a NUL-terminated path and plain flags; the descriptor is owned below.
            let raw = unsafe { libc::open(c_path.as_ptr(), flags) };
            if raw < 0 {
                return Err(failed(path, "cannot open it", io::Error::last_os_error()));
            }
            // SAFETY: `raw` is a descriptor just opened and owned by nothing else.
            let fd = unsafe { OwnedFd::from_raw_fd(raw) };
            let raw = fd.as_raw_fd();
            // SAFETY: flock on a valid descriptor.
            if unsafe { libc::flock(raw, libc::LOCK_EX | libc::LOCK_NB) } != 0 {
                let e = io::Error::last_os_error();
                return Err(io::Error::new(
                    io::ErrorKind::ResourceBusy,
                    format!(
                        "serial device {} is busy: another program holds it (QGroundControl, \
                         MAVProxy, ModemManager, another sixdof?): {e}",
                        path.display()
                    ),
                ));
            }
            // SAFETY: termios is plain data; tcgetattr fills it in.
            let mut tio: libc::termios = unsafe { std::mem::zeroed() };
            if unsafe { libc::tcgetattr(raw, &mut tio) } != 0 {
                let e = io::Error::last_os_error();
                return Err(failed(path, "not a serial device (tcgetattr)", e));
            }
            // SAFETY: cfmakeraw and the speed setters only write into `tio`.
            unsafe {
                libc::cfmakeraw(&mut tio);
                libc::cfsetispeed(&mut tio, speed);
                libc::cfsetospeed(&mut tio, speed);
            }
            tio.c_cflag |= libc::CLOCAL | libc::CREAD;
            tio.c_cflag &= !(libc::CSTOPB | libc::CRTSCTS | libc::PARENB);
            tio.c_iflag &= !(libc::IXON | libc::IXOFF | libc::IXANY);
            tio.c_cc[libc::VMIN] = 0;
            tio.c_cc[libc::VTIME] = 0;
            // SAFETY: a valid descriptor and a termios filled in above.
            if unsafe { libc::tcsetattr(raw, libc::TCSANOW, &tio) } != 0 {
                let e = io::Error::last_os_error();
                return Err(failed(
                    path,
                    &format!("cannot set raw mode at {baud} baud"),
                    e,
                ));
            }
            // SAFETY: ioctl without an argument and tcflush on a valid descriptor; a driver
            // that refuses exclusive mode still works, so the result is not checked.
            unsafe {
                libc::ioctl(raw, libc::TIOCEXCL);
                libc::tcflush(raw, libc::TCIOFLUSH);
            }
            Ok(SerialDevice {
                fd,
                pending: Vec::with_capacity(PENDING_CAPACITY),
            })
        }

        /// Wait at most `wait` for bytes and read what there is into `buf` (0: none yet).
        /// Err: the device went away, and why.
        pub fn wait_and_read(&mut self, wait: Duration, buf: &mut [u8]) -> Result<usize, String> {
            if !self.pending.is_empty() {
                self.flush_pending()
                    .map_err(|e| format!("write error: {e}"))?;
            }
            let raw = self.fd.as_raw_fd();
            let mut pfd = libc::pollfd {
                fd: raw,
                events: libc::POLLIN,
                revents: 0,
            };
            let ts = libc::timespec {
                tv_sec: wait.as_secs() as libc::time_t,
                tv_nsec: wait.subsec_nanos() as libc::c_long,
            };
            // SAFETY: one pollfd, a timespec, no signal mask.
            let n = unsafe { libc::ppoll(&mut pfd, 1, &ts, std::ptr::null()) };
            if n < 0 {
                let e = io::Error::last_os_error();
                return match e.kind() {
                    io::ErrorKind::Interrupted => Ok(0),
                    _ => Err(format!("poll error: {e}")),
                };
            }
            if n == 0 {
                return Ok(0);
            }
            let hung_up = pfd.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0;
            if pfd.revents & libc::POLLIN != 0 {
                // SAFETY: reading into a buffer of its own length.
                let r = unsafe { libc::read(raw, buf.as_mut_ptr().cast(), buf.len()) };
                if r > 0 {
                    return Ok(r as usize);
                }
                if r == 0 {
                    return Err("end of file (the device hung up)".into());
                }
                let e = io::Error::last_os_error();
                if e.kind() != io::ErrorKind::WouldBlock && e.kind() != io::ErrorKind::Interrupted {
                    return Err(format!("read error: {e}"));
                }
            }
            if hung_up {
                return Err("the device hung up".into());
            }
            Ok(0)
        }

        /// Send `bytes` without blocking (module documentation): false when the driver's
        /// queue is still full of earlier output and they were dropped whole.
        pub fn send(&mut self, bytes: &[u8]) -> io::Result<bool> {
            if !self.pending.is_empty() {
                self.flush_pending()?;
                if !self.pending.is_empty() {
                    return Ok(false);
                }
            }
            let n = self.write(bytes)?;
            self.pending.extend_from_slice(&bytes[n..]);
            Ok(true)
        }

        fn flush_pending(&mut self) -> io::Result<()> {
            let n = self.write(&self.pending)?;
            self.pending.drain(..n);
            Ok(())
        }

        /// Write what the driver takes now (0 when its queue is full).
        fn write(&self, bytes: &[u8]) -> io::Result<usize> {
            let mut at = 0;
            while at < bytes.len() {
                let rest = &bytes[at..];
                // SAFETY: writing from a slice of its own length.
                let r =
                    unsafe { libc::write(self.fd.as_raw_fd(), rest.as_ptr().cast(), rest.len()) };
                if r >= 0 {
                    at += r as usize;
                    continue;
                }
                let e = io::Error::last_os_error();
                match e.kind() {
                    io::ErrorKind::Interrupted => {}
                    io::ErrorKind::WouldBlock => break,
                    _ => return Err(e),
                }
            }
            Ok(at)
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod unsupported {
    use std::io;
    use std::path::Path;
    use std::time::Duration;

    /// Serial devices are opened on Linux only.
    #[derive(Debug)]
    pub struct SerialDevice;

    impl SerialDevice {
        pub fn open(path: &Path, _baud: u32) -> io::Result<SerialDevice> {
            Err(io::Error::new(
                io::ErrorKind::Unsupported,
                format!(
                    "serial device {}: serial links run on Linux only",
                    path.display()
                ),
            ))
        }

        pub fn wait_and_read(&mut self, _: Duration, _: &mut [u8]) -> Result<usize, String> {
            Err("unsupported".into())
        }

        pub fn send(&mut self, _: &[u8]) -> io::Result<bool> {
            Ok(false)
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;
    use std::os::fd::OwnedFd;

    fn pty() -> (OwnedFd, PathBuf) {
        openpty().expect("a pseudo-terminal pair")
    }

    fn write_fd(fd: &OwnedFd, bytes: &[u8]) {
        use std::os::fd::AsRawFd;
        // SAFETY: writing from a slice of its own length.
        let n = unsafe { libc::write(fd.as_raw_fd(), bytes.as_ptr().cast(), bytes.len()) };
        assert_eq!(n, bytes.len() as isize);
    }

    /// Raw mode: every byte value passes both ways unchanged (no echo, no CR/LF
    /// translation, no XON/XOFF, no line editing: 0x0A, 0x0D, 0x03, 0x11, 0x13, 0x7F and
    /// 0xFD among them).
    #[test]
    fn a_pty_opened_raw_passes_every_byte_value_unchanged() {
        let (master, path) = pty();
        let mut port = SerialPort::open(&path, 921600).expect("the pty opens");
        let all: Vec<u8> = (0..=255u8).collect();
        write_fd(&master, &all);
        let mut got = Vec::new();
        let mut buf = [0u8; 1024];
        let end = Instant::now() + Duration::from_secs(2);
        while got.len() < all.len() && Instant::now() < end {
            if let SerialEvent::Bytes(n) = port.wait(Duration::from_millis(50), &mut buf) {
                got.extend_from_slice(&buf[..n]);
            }
        }
        assert_eq!(got, all);
        assert_eq!(port.send(&all), Ok(true));
        let mut back = vec![0u8; 512];
        use std::os::fd::AsRawFd;
        // SAFETY: reading into a buffer of its own length.
        let n = unsafe { libc::read(master.as_raw_fd(), back.as_mut_ptr().cast(), back.len()) };
        assert_eq!(&back[..n as usize], &all[..]);
    }

    /// The far end closing is a hang-up; the path opened again is the device back.
    #[test]
    fn a_closed_far_end_is_gone_and_a_path_that_comes_back_is_back() {
        let (master, path) = pty();
        let mut port = SerialPort::open(&path, 57600).expect("the pty opens");
        drop(master);
        let mut buf = [0u8; 64];
        match port.wait(Duration::from_millis(500), &mut buf) {
            SerialEvent::Gone(why) => assert!(why.contains("hung up") || why.contains("error")),
            other => panic!("expected Gone, got {other:?}"),
        }
        assert!(!port.is_open());
        // another pty at another path: point the port there, as a re-plugged USB device
        // appears at its path again
        let (_master2, path2) = pty();
        port.path = path2;
        let end = Instant::now() + Duration::from_secs(2);
        let mut back = false;
        while Instant::now() < end && !back {
            back = port.wait(Duration::from_millis(50), &mut buf) == SerialEvent::Back;
        }
        assert!(back && port.is_open());
    }

    /// A device that does not exist, one that is not a terminal and one another program
    /// holds are refused with the path and the OS error.
    #[test]
    fn missing_busy_and_non_tty_devices_are_refused_naming_them() {
        let missing = Path::new("/dev/ttyNO_SUCH_DEVICE_9");
        let e = SerialPort::open(missing, 921600).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        let text = e.to_string();
        assert!(
            text.contains("/dev/ttyNO_SUCH_DEVICE_9") && text.contains("os error 2"),
            "{text}"
        );

        let file = std::env::temp_dir().join(format!("sixdof-not-a-tty-{}", std::process::id()));
        std::fs::write(&file, b"x").unwrap();
        let text = SerialPort::open(&file, 921600).unwrap_err().to_string();
        let _ = std::fs::remove_file(&file);
        assert!(
            text.contains("not a serial device") && text.contains("os error 25"),
            "{text}"
        );

        let (_master, path) = pty();
        let _first = SerialPort::open(&path, 921600).expect("the pty opens");
        let e = SerialPort::open(&path, 921600).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::ResourceBusy);
        assert!(e.to_string().contains("is busy"), "{e}");

        assert!(check_baud(921600).is_ok());
        assert!(check_baud(12345).unwrap_err().contains("57600"));
    }

    /// A far end that does not read: the driver's queue fills, what does not fit is kept
    /// whole and goes first, and new output is refused meanwhile, never blocking.
    #[test]
    fn a_full_output_queue_refuses_new_bytes_without_blocking() {
        let (_master, path) = pty();
        let mut port = SerialPort::open(&path, 921600).expect("the pty opens");
        let chunk = [0x55u8; 1000];
        let t0 = Instant::now();
        let mut refused = 0;
        for _ in 0..1000 {
            if !port.send(&chunk).expect("no write error") {
                refused += 1;
            }
        }
        assert!(refused > 0, "a pty's queue holds less than 1 MB");
        assert!(
            t0.elapsed() < Duration::from_secs(1),
            "sending never blocks"
        );
    }
}
