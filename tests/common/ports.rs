//! Ports for the tests that open sockets. No test uses a well-known port (PX4's TCP 4560 and
//! UDP 14550/14560, ArduPilot's UDP 9002, ...): the suite must pass with a PX4 SITL, an
//! ArduPilot SITL or another plant running beside it (.ci/run holds TCP 4560 and UDP 9002
//! open while it runs the suite), and with a second copy of the suite running at once.
//!
//! * [`free_udp_port`], [`free_tcp_port`]: a port the OS picks (bound to port 0 on loopback,
//!   then released for the code under test to bind): a ground station's port, a stand-in's.
//! * [`instance`]: a plant instance (`--instance N`, [`sixdof::link::RunConfig::instance`])
//!   for the tests that start a plant on its autopilot ports: TCP 4560+N, UDP 14560+N and
//!   UDP 9002+10N. It comes from the tests' range [`TEST_INSTANCES`] (TCP 4660..4809, UDP
//!   14660..14809 and 10002..11492: above every instance a developer runs by hand, below the
//!   OS's ephemeral ports, and below 255 so that PX4's system id 1 + N, which the stand-in
//!   uses, fits its byte); every call in a test binary gets another one, and only one whose
//!   three ports are all free when it is handed out.
//! * [`instances`]: `n` consecutive such instances (a campaign's `instance_base`).
//!
//! A new test that opens a socket takes its ports from here.

use std::net::{Ipv4Addr, TcpListener, UdpSocket};
use std::ops::Range;
use std::sync::Mutex;

/// The plant instances the tests use (module documentation).
pub const TEST_INSTANCES: Range<u16> = 100..250;

/// A UDP port on loopback that nothing used when the OS handed it out.
pub fn free_udp_port() -> u16 {
    UdpSocket::bind((Ipv4Addr::LOCALHOST, 0))
        .and_then(|s| s.local_addr())
        .expect("an ephemeral UDP port")
        .port()
}

/// A TCP port on loopback that nothing used when the OS handed it out.
pub fn free_tcp_port() -> u16 {
    TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .and_then(|s| s.local_addr())
        .expect("an ephemeral TCP port")
        .port()
}

/// Whether a plant of `instance` could bind (or send to, for PX4's UDP port) every
/// autopilot port now.
fn ports_free(instance: u16) -> bool {
    let lo = Ipv4Addr::LOCALHOST;
    TcpListener::bind((lo, 4560 + instance)).is_ok()
        && UdpSocket::bind((lo, 14560 + instance)).is_ok()
        && UdpSocket::bind((lo, 9002 + 10 * instance)).is_ok()
}

/// The next instance of the range to try: starts at an offset of the process id, so that
/// two test binaries (or two copies of the suite) running at once start apart.
static NEXT: Mutex<Option<u16>> = Mutex::new(None);

/// `n` consecutive plant instances of [`TEST_INSTANCES`] whose ports are all free now and
/// that no earlier call of this test binary handed out; returns the first.
pub fn instances(n: u16) -> u16 {
    let len = TEST_INSTANCES.end - TEST_INSTANCES.start;
    assert!(n >= 1 && n < len, "{n} instances");
    let mut next = NEXT.lock().unwrap_or_else(|p| p.into_inner());
    let mut offset = next.unwrap_or((std::process::id() % u32::from(len)) as u16);
    for _ in 0..len {
        if offset + n > len {
            offset = 0;
        }
        let first = TEST_INSTANCES.start + offset;
        let free = (first..first + n).all(ports_free);
        offset = (offset + n) % len;
        if free {
            *next = Some(offset);
            return first;
        }
    }
    panic!(
        "no {n} consecutive plant instances in {TEST_INSTANCES:?} have their ports (TCP \
         4560+N, UDP 14560+N, UDP 9002+10N) free"
    );
}

/// A plant instance whose autopilot ports are free now (module documentation).
pub fn instance() -> u16 {
    instances(1)
}
