//! Interrupts of a headless run (`sixdof fly`, `sixdof batch`): SIGINT (Ctrl-C) and SIGTERM
//! set a flag that the flight loop looks at between steps ([`requested`]), so that a run
//! stops on a whole CSV row, flushes what it wrote and says where it stopped, instead of
//! dying mid-number. A process that inherited SIGINT ignored (started in the background by
//! a non-interactive shell, as POSIX shells start `cmd &`) keeps ignoring it, as such a job
//! should; SIGTERM is honoured always. A second signal while the first is being handled
//! ends the process at once (the default action), a way out should the flush hang.
//!
//! The exit code of an interrupted command is the shells' 128 + signal number: 130 for
//! SIGINT, 143 for SIGTERM ([`exit_code`]).
//!
//! Only [`install`] touches the operating system (POSIX `sigaction`; elsewhere nothing is
//! installed and runs end as the system ends them); without it [`requested`] stays false.
//!
//! May use: nothing of the crate (an operating-system edge of the simulation layer).

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal received (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// SIGINT's number (POSIX).
pub const SIGINT: i32 = 2;
/// SIGTERM's number (POSIX).
pub const SIGTERM: i32 = 15;

/// Whether a run was asked to stop.
pub fn requested() -> bool {
    SIGNAL.load(Ordering::Relaxed) != 0
}

/// The signal that asked it, if one did.
pub fn signal() -> Option<i32> {
    match SIGNAL.load(Ordering::Relaxed) {
        0 => None,
        s => Some(s),
    }
}

/// The signal's name, for messages.
pub fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// The exit code of a command a signal stopped: 128 + its number (130 SIGINT, 143 SIGTERM).
pub fn exit_code(signal: i32) -> u8 {
    (128 + signal).clamp(0, 255) as u8
}

#[cfg(unix)]
extern "C" fn on_signal(signal: libc::c_int) {
    // async-signal-safe: an atomic swap, and on a second signal sigaction + raise
    if SIGNAL.swap(signal, Ordering::Relaxed) != 0 {
        // SAFETY: both calls are async-signal-safe (POSIX.1-2017, 2.4.3); the zeroed
        // sigaction is SIG_DFL with an empty mask.
        unsafe {
            let mut dfl: libc::sigaction = std::mem::zeroed();
            dfl.sa_sigaction = libc::SIG_DFL;
            libc::sigaction(signal, &dfl, std::ptr::null_mut());
            libc::raise(signal);
        }
    }
}

/// Catch SIGTERM, and SIGINT unless it is ignored (module documentation). Idempotent.
#[cfg(unix)]
pub fn install() {
    // SAFETY: sigaction with a valid, zero-initialised struct (empty mask) and a handler
    // that only does async-signal-safe work; the old action is read into a local.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        let sigint_ignored = libc::sigaction(libc::SIGINT, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN;
        let mut act: libc::sigaction = std::mem::zeroed();
        act.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        act.sa_flags = libc::SA_RESTART;
        libc::sigemptyset(&mut act.sa_mask);
        libc::sigaction(libc::SIGTERM, &act, std::ptr::null_mut());
        if !sigint_ignored {
            libc::sigaction(libc::SIGINT, &act, std::ptr::null_mut());
        }
    }
}

/// Nothing to install off POSIX systems.
#[cfg(not(unix))]
pub fn install() {}
