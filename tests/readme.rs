//! The README's command examples, run as a user would type them: every `sixdof ...` line of
//! its "Other things it does" block, in a scratch directory that sees the repository's
//! `airframes/`, `campaigns/`, `tests/` and `tools/` (the paths the examples name) and holds the README's example
//! files (a ```toml block opening `# NAME.toml:`), with optional `[...]` parts left out and
//! then all put in. Headless commands must exit 0; `sixdof run` lines must still be
//! serving after a second (no start-up error) and are then stopped.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The `sixdof` commands of the README's "Other things it does" block, continuation lines
/// joined and comments dropped.
fn readme_commands() -> Vec<String> {
    let readme = std::fs::read_to_string(repo().join("README.md")).expect("README.md");
    let section = readme
        .split("## Other things it does")
        .nth(1)
        .expect("the README has an 'Other things it does' section");
    let block = section
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a sh block in that section");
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
            if c.starts_with("sixdof ") {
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

fn run_example(dir: &Path, cmd: &str) {
    let args: Vec<&str> = cmd.split_whitespace().skip(1).collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(&args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sixdof");
    if args.first() == Some(&"run") {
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
