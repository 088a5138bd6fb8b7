//! The lean build (`cargo build --no-default-features`: no Rerun SDK, no `view` feature).
//! The viewer's own tests (tests/view.rs, view_links.rs, view_picture.rs) are built with the
//! feature only; here they are said skipped, and what the lean binary does instead is
//! checked: `fly --rrd`, `run --view` and `sixdof view` stop with an error that says how to
//! get the viewer, before any flight or socket. With the feature this file is empty.
#![cfg(not(feature = "view"))]

mod common;

use std::process::Command;

fn refused(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("sixdof");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "{args:?} ran without a viewer: {err}"
    );
    assert!(
        err.contains("built without its viewer") && err.contains("`view` feature"),
        "{args:?}: {err}"
    );
    err
}

#[test]
fn the_lean_build_says_how_to_get_the_viewer() {
    eprintln!(
        "\n==================== SKIP: tests/view.rs, view_links.rs, view_picture.rs \
         (the `view` feature is off in this build) ====================\n"
    );
    let dir = std::env::temp_dir().join(format!("sixdof-view-lean-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("x.rrd");
    let scenario = common::path("tests/scenarios/nesc_sphere_norot.toml");
    let csv = dir.join("f.csv");
    refused(&[
        "fly",
        scenario.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(!csv.exists(), "no flight before the refusal");
    // an instance of the tests' range: refused before it binds anything
    let instance = common::ports::instance().to_string();
    refused(&["run", "--instance", &instance, "--view=127.0.0.1:1"]);
    std::fs::write(
        &csv,
        "t_s,north_m,east_m,down_m,q0,q1,q2,q3\n0,0,0,0,1,0,0,0\n",
    )
    .unwrap();
    refused(&[
        "view",
        csv.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(!rrd.exists());
}
