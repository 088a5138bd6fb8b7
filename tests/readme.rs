//! The README's command examples, run as a user would type them: every `sixdof ...` line of
//! its "Other things it does" block, in a scratch directory that sees the repository's
//! `airframes/`, `campaigns/`, `tests/` and `tools/` (the paths the examples name) and holds
//! the README's example files (a ```toml block opening `# NAME.toml:`), with optional `[...]`
//! parts left out and then all put in. Headless commands must exit 0; `sixdof run` lines
//! must still be serving after a second (no start-up error) and are then stopped. The
//! block's MAVProxy session (`mavproxy.py --master ...` and the commands typed at its
//! `MAV>` prompt) runs against the `sixdof run` line whose `--gcs` it names, and must set
//! the parameter on the plant.
//!
//! Ports: a `sixdof run` line runs on an instance and a ground-station port of the tests'
//! own (`common::ports`: its `--instance` replaced or added, its `--gcs` port replaced), so
//! the examples run beside a PX4 or ArduPilot SITL on the default ports; everything else is
//! as the README has it.

mod common;

use common::child_io::{lines_of, mavproxy, wait_for_line};
use common::ports;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The README's "Other things it does" block.
fn readme_block() -> String {
    let readme = std::fs::read_to_string(repo().join("README.md")).expect("README.md");
    let section = readme
        .split("## Other things it does")
        .nth(1)
        .expect("the README has an 'Other things it does' section");
    section
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a sh block in that section")
        .to_string()
}

/// The `sixdof` commands of the README's "Other things it does" block, continuation lines
/// joined and comments dropped.
fn readme_commands() -> Vec<String> {
    commands_of(&readme_block(), "sixdof ")
}

/// The commands of a sh block that start with `prefix`, continuation lines joined and
/// comments dropped.
fn commands_of(block: &str, prefix: &str) -> Vec<String> {
    let mut commands = Vec::new();
    let mut current = String::new();
    for line in block.lines() {
        let code = line.split(" #").next().unwrap_or("").trim_end();
        let code = if code.trim_start().starts_with('#') {
            ""
        } else {
            code
        };
        let (code, continues) = match code.strip_suffix('\\') {
            Some(c) => (c, true),
            None => (code, false),
        };
        current.push_str(code.trim());
        current.push(' ');
        if !continues {
            let c = current.trim().to_string();
            if c.starts_with(prefix) {
                commands.push(c);
            }
            current.clear();
        }
    }
    commands
}

/// `cmd` without its `[...]` parts, and with them all (brackets dropped).
fn variants(cmd: &str) -> Vec<String> {
    let mut without = String::new();
    let mut depth = 0;
    for ch in cmd.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => without.push(ch),
            _ => {}
        }
    }
    let with: String = cmd.chars().filter(|c| *c != '[' && *c != ']').collect();
    let norm = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let (without, with) = (norm(&without), norm(&with));
    if without == with {
        vec![with]
    } else {
        vec![without, with]
    }
}

/// The README's example files: each ```toml block whose first line is `# NAME.toml: ...`.
fn readme_files() -> Vec<(String, String)> {
    let readme = std::fs::read_to_string(repo().join("README.md")).expect("README.md");
    readme
        .split("```toml\n")
        .skip(1)
        .filter_map(|b| {
            let body = b.split("```").next()?;
            let name = body.lines().next()?.strip_prefix("# ")?.split(':').next()?;
            name.ends_with(".toml")
                .then(|| (name.to_string(), body.to_string()))
        })
        .collect()
}

/// A scratch directory that sees the repository's `airframes/`, `campaigns/`, `tests/` and
/// `tools/` and holds the README's example files.
fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-readme-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, body) in readme_files() {
        std::fs::write(dir.join(name), body).unwrap();
    }
    for sub in ["airframes", "campaigns", "tests", "tools"] {
        let link = dir.join(sub);
        if !link.exists() {
            std::os::unix::fs::symlink(repo().join(sub), &link).unwrap();
        }
    }
    dir
}

/// The arguments of a `sixdof ...` example, on the tests' ports when it is a `run`: its
/// `--instance` replaced (or added) with a free test instance, the port of its `--gcs
/// udp:HOST:PORT` replaced with a free one (the same one for every line that names the same
/// README port, kept in `gcs_ports`).
fn on_test_ports(cmd: &str, gcs_ports: &mut BTreeMap<u16, u16>) -> Vec<String> {
    let mut args: Vec<String> = cmd.split_whitespace().skip(1).map(String::from).collect();
    if args.first().map(String::as_str) != Some("run") {
        return args;
    }
    let instance = ports::instance().to_string();
    match args.iter().position(|a| a == "--instance") {
        Some(k) => args[k + 1] = instance,
        None => args.extend(["--instance".to_string(), instance]),
    }
    if let Some(k) = args.iter().position(|a| a == "--gcs") {
        let (host, port) = args[k + 1]
            .rsplit_once(':')
            .expect("--gcs udp:HOST:PORT in the README");
        let readme_port: u16 = port.parse().expect("a port number");
        let port = *gcs_ports
            .entry(readme_port)
            .or_insert_with(ports::free_udp_port);
        args[k + 1] = format!("{host}:{port}");
    }
    args
}

fn run_example(dir: &Path, cmd: &str) {
    let args = on_test_ports(cmd, &mut BTreeMap::new());
    let mut child = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(&args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sixdof");
    if args.first().map(String::as_str) == Some("run") {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(1) {
            if let Some(status) = child.try_wait().unwrap() {
                let out = child.wait_with_output().unwrap();
                panic!(
                    "`{cmd}` exited at start ({status}): {}",
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
        return;
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "`{cmd}` failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_readme_command_example_runs() {
    let commands = readme_commands();
    for needed in ["sixdof run", "sixdof fly", "sixdof check", "sixdof trim"] {
        assert!(
            commands.iter().any(|c| c.starts_with(needed)),
            "the README shows `{needed}`: {commands:?}"
        );
    }
    let dir = scratch();
    for cmd in &commands {
        for v in variants(cmd) {
            run_example(&dir, &v);
        }
    }
    // the outputs the examples name were written where the user ran them
    for written in ["sphere.csv", "trimmed.toml", "run.csv"] {
        assert!(dir.join(written).is_file(), "no {written}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The README's live parameter change, as a user types it: the `sixdof run` line whose
/// `--gcs` names MAVProxy's port, then `mavproxy.py --master ...` and, once MAVProxy has
/// the parameter list, each command the README shows at its `MAV>` prompt. The plant must
/// log the change (`parameter NAME set to VALUE ... source=live`), which it does only for a
/// PARAM_SET it applied.
#[test]
fn the_readmes_mavproxy_session_sets_a_parameter_on_the_plant() {
    let Some(python) = common::python_with(
        "pymavlink, MAVProxy.modules.lib.mp_module",
        "MAVProxy/pymavlink",
    ) else {
        return;
    };
    let block = readme_block();
    let session = commands_of(&block, "mavproxy.py ");
    assert_eq!(
        session.len(),
        1,
        "one MAVProxy session in the README: {session:?}"
    );
    let typed: Vec<&str> = block
        .lines()
        .filter_map(|l| l.split_once("MAV> ").map(|(_, c)| c.trim()))
        .collect();
    assert!(
        typed.iter().any(|c| c.starts_with("param set SIM_")),
        "the README types a `param set SIM_...` at MAVProxy's prompt: {typed:?}"
    );
    let master = session[0]
        .split_whitespace()
        .skip_while(|a| *a != "--master")
        .nth(1)
        .expect("mavproxy.py --master ADDR");
    let readme_port: u16 = master.rsplit(':').next().unwrap().parse().unwrap();
    let run = readme_commands()
        .into_iter()
        .find(|c| c.starts_with("sixdof run") && c.contains(&format!(":{readme_port}")))
        .expect("a `sixdof run --gcs` line for MAVProxy's port");
    let received = format!("Received {} parameters", sixdof::sim::params::PARAMS.len());
    assert!(
        block.contains(&received),
        "the README says what MAVProxy prints once it has the list: `{received}`"
    );
    let mut gcs_ports = BTreeMap::new();
    let mut plant = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(on_test_ports(&run, &mut gcs_ports))
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sixdof run");
    let plant_lines = lines_of(plant.stderr.take().unwrap());
    let port = gcs_ports[&readme_port];
    let args: Vec<String> = session[0]
        .split_whitespace()
        .skip(1)
        .map(|a| a.replace(&format!(":{readme_port}"), &format!(":{port}")))
        .collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut mp = mavproxy(&python, &args);
    let mp_lines = lines_of(mp.stdout.take().unwrap());
    let mut mp_seen = String::new();
    let fetched = wait_for_line(&mp_lines, &received, Duration::from_secs(30), &mut mp_seen);
    let mut stdin = mp.stdin.take().unwrap();
    for c in &typed {
        writeln!(stdin, "{c}").unwrap();
    }
    let (name, value) = typed
        .iter()
        .find_map(|c| c.strip_prefix("param set "))
        .and_then(|nv| nv.split_once(' '))
        .unwrap();
    let mut plant_seen = String::new();
    let set = fetched
        && wait_for_line(
            &plant_lines,
            &format!("parameter {name} set to {value}"),
            Duration::from_secs(10),
            &mut plant_seen,
        );
    drop(stdin);
    let _ = mp.kill();
    let _ = mp.wait();
    let _ = plant.kill();
    let _ = plant.wait();
    while let Ok(l) = mp_lines.try_recv() {
        mp_seen.push_str(&l);
        mp_seen.push('\n');
    }
    assert!(
        fetched,
        "MAVProxy never received the parameter list:\n{mp_seen}"
    );
    assert!(
        set,
        "the plant did not apply `{name} = {value}`:\n--- MAVProxy ---\n{mp_seen}\n--- plant ---\n{plant_seen}"
    );
}

/// The Python-dependent tests find the README's venv (`.venv/bin/python`) when
/// `SIXDOF_PYTHON` is unset, before falling back to `python3`; `SIXDOF_PYTHON` wins.
#[test]
fn the_tests_python_is_the_readmes_venv_when_sixdof_python_is_unset() {
    assert!(
        std::fs::read_to_string(repo().join("README.md"))
            .unwrap()
            .contains("python3 -m venv .venv"),
        "the README's venv is .venv"
    );
    let root = std::env::temp_dir().join(format!("sixdof-venv-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    assert_eq!(common::python_of(None, &root), "python3");
    std::fs::create_dir_all(root.join(".venv/bin")).unwrap();
    std::fs::write(root.join(".venv/bin/python"), "").unwrap();
    let venv = root.join(".venv/bin/python").display().to_string();
    assert_eq!(common::python_of(None, &root), venv);
    assert_eq!(common::python_of(Some(String::new()), &root), venv);
    assert_eq!(common::python_of(Some("/opt/py".into()), &root), "/opt/py");
    std::fs::remove_dir_all(&root).ok();
}
