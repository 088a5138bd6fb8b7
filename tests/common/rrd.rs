//! The viewer's tests' helpers (tests/view.rs, tests/view_links.rs): a scratch folder, a
//! Rerun recording read back with Rerun's Python SDK (tools/rrd_check.py), the Python that
//! has the SDK.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// An empty folder of this test process, `sixdof-<prefix>-<pid>-<name>` in the temp dir.
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// What tools/rrd_check.py reads from a recording: its entities and their rows, the pose,
/// the events (JSON).
pub fn read_back(python: &str, rrd: &Path) -> Value {
    let out = Command::new(python)
        .arg(super::path("tools/rrd_check.py"))
        .arg(rrd)
        .output()
        .expect("run rrd_check.py");
    assert!(
        out.status.success(),
        "rrd_check.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// The tests' Python with the Rerun SDK (`SKIP:` without it, a failure under `CI`).
pub fn rerun_python() -> Option<String> {
    super::python_with("rerun.experimental", "Rerun SDK (rerun-sdk)")
}
