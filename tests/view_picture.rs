//! The picture test: a recording of a shipped scenario (`fly --rrd` of the tiltrotor's
//! transition) opened in Rerun's native viewer under Xvfb (Mesa's Vulkan software driver),
//! a screenshot taken, and its 3-D view proven drawn by pixel statistics
//! (tools/rrd_screenshot.py): many colours, no single colour over most of it, and the
//! vehicle's own colours (orange surfaces, blue rotor discs, red thrust arrows) present.
//! The PNG is kept where `SIXDOF_SCREENSHOT_TO` says (docs/view-tiltrotor.png is one).
//!
//! Needs `xvfb-run`, Mesa's Vulkan driver (Debian: xvfb, mesa-vulkan-drivers) and the
//! viewer of the rerun-sdk wheel in `SIXDOF_PYTHON`: without them `SKIP:`, a failure under
//! `CI` (.ci/run installs them).
#![cfg(feature = "view")]

mod common;

use common::{in_ci, python_with};
use serde_json::Value;
use std::io::Write;
use std::process::Command;

fn skip(why: &str) {
    if in_ci() {
        panic!("{why}; CI must have it (.ci/run installs xvfb and mesa-vulkan-drivers)");
    }
    let _ = writeln!(
        std::io::stderr(),
        "\n==================== SKIP: {why} ====================\n"
    );
}

#[test]
fn the_viewer_draws_the_vehicle_in_its_3d_view() {
    let Some(python) = python_with("rerun", "Rerun SDK (rerun-sdk)") else {
        return;
    };
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        return skip("no xvfb-run (apt-get install xvfb mesa-vulkan-drivers)");
    }
    let dir = std::env::temp_dir().join(format!("sixdof-view-picture-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("tiltrotor.rrd");
    let out = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "fly",
            common::path("tests/scenarios/view_tiltrotor_faults.toml")
                .to_str()
                .unwrap(),
            "--out",
            dir.join("f.csv").to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ])
        .output()
        .expect("sixdof fly");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = match std::env::var_os("SIXDOF_SCREENSHOT_TO") {
        Some(p) => std::path::PathBuf::from(p),
        None => dir.join("shot.png"),
    };
    let shot = Command::new(&python)
        .arg(common::path("tools/rrd_screenshot.py"))
        .arg(&rrd)
        .arg("--out")
        .arg(&png)
        .output()
        .expect("rrd_screenshot.py");
    if shot.status.code() == Some(3) {
        return skip(&format!(
            "the viewer wrote no screenshot: {}",
            String::from_utf8_lossy(&shot.stderr).trim()
        ));
    }
    assert!(
        shot.status.success(),
        "{}",
        String::from_utf8_lossy(&shot.stderr)
    );
    let s: Value = serde_json::from_slice(&shot.stdout).expect("JSON");
    eprintln!("screenshot {}: {s}", png.display());
    assert!(s["width"].as_u64().unwrap() >= 1200, "{s}");
    // a blank view is one colour (or a handful of anti-aliased grid lines)
    assert!(s["distinct_colours"].as_u64().unwrap() > 40, "{s}");
    assert!(s["background_share"].as_f64().unwrap() < 0.9, "{s}");
    assert!(
        s["vehicle_pixels"].as_u64().unwrap() > 2000,
        "the vehicle is drawn: {s}"
    );
}
