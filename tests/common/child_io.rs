//! A child process's output as the tests read it, line by line while it runs: the lines of
//! a pipe on a channel ([`lines_of`]), waiting for a line that says something
//! ([`wait_for_line`]), the lines of a while ([`lines_for`]); `sixdof run` with its stderr
//! read so ([`sixdof_run`]), and MAVProxy started as a user starts it ([`mavproxy`]).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Every line a child writes to `pipe`, as it writes it.
pub fn lines_of(pipe: impl std::io::Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Wait up to `limit` for a line of `rx` that contains `what`; every line seen is appended
/// to `seen`.
pub fn wait_for_line(
    rx: &mpsc::Receiver<String>,
    what: &str,
    limit: Duration,
    seen: &mut String,
) -> bool {
    let end = Instant::now() + limit;
    while let Some(left) = end.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(line) => {
                seen.push_str(&line);
                seen.push('\n');
                if line.contains(what) {
                    return true;
                }
            }
            Err(_) => return false,
        }
    }
    false
}

/// The lines of `rx` over `wait` (fewer if the child closes the pipe).
pub fn lines_for(rx: &mpsc::Receiver<String>, wait: Duration) -> Vec<String> {
    let end = Instant::now() + wait;
    let mut lines = Vec::new();
    while let Some(left) = end.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(l) => lines.push(l),
            Err(_) => break,
        }
    }
    lines
}

/// `sixdof run ARGS` (no colours), killed when dropped, and the lines of its stderr (the
/// start-up log, the status line, the warnings) as it writes them.
pub fn sixdof_run(args: &[&str]) -> (super::KillOnDrop, mpsc::Receiver<String>) {
    let mut child = super::KillOnDrop {
        child: Command::new(env!("CARGO_BIN_EXE_sixdof"))
            .arg("run")
            .args(args)
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sixdof run"),
        name: "sixdof run",
    };
    let lines = lines_of(child.child.stderr.take().unwrap());
    (child, lines)
}

/// MAVProxy as the README starts it, with its default modules: `mavproxy.py` beside the
/// Python of the tests (a venv's script), else that Python's `-m MAVProxy.mavproxy`; no
/// state on disk, stdin and stdout piped (commands typed at its prompt, what it prints).
pub fn mavproxy(python: &str, args: &[&str]) -> Child {
    let script = Path::new(python).with_file_name("mavproxy.py");
    let mut cmd = if script.is_file() {
        Command::new(script)
    } else {
        let mut c = Command::new(python);
        c.args(["-m", "MAVProxy.mavproxy"]);
        c
    };
    cmd.args(args)
        .arg("--no-state")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start MAVProxy")
}
