//! `sixdof check` as a user runs it on an airframe file of their own: which figures it
//! prints for what kind of vehicle, and the commands it suggests.

use std::path::PathBuf;
use std::process::Command;

fn check(airframe: &str) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["check", airframe])
        .output()
        .expect("run sixdof");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A scratch directory (one per test: they run at once) with `myquad.toml`: the quadx with
/// an `[aero]` table of body drag only (0.01 m^2 drag area, no lift terms).
fn drag_quad(test: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("sixdof-check-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("myquad.toml");
    std::fs::write(
        &file,
        "extends = \"quadx\"\nname = \"myquad\"\n[aero]\ns_ref_m2 = 0.01\ncd0 = 1.0\n",
    )
    .unwrap();
    (dir, file)
}

/// A quad with body drag still hovers on its rotors: check keeps the hover figures (the
/// quadx's own, 0.7284..0.7314 at 588 m: the drag does nothing at rest), and the command it
/// names is the one that gives them, with the path as given, not the file's `name`.
#[test]
fn a_quad_with_body_drag_keeps_its_hover_figures_and_the_path_given() {
    let (dir, file) = drag_quad("hover");
    let (code, out, err) = check(file.to_str().unwrap());
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, Some(0), "{err}");
    let hover = format!(
        "hover at 588 m (`sixdof trim {}`): 4 motors at 0.7284..0.7314",
        file.display()
    );
    assert!(out.contains(&hover), "{hover}\nin\n{out}");
    assert!(!out.contains("sixdof trim myquad"), "{out}");
}

/// A static margin needs a lift-curve slope: for a body with drag only, check says why
/// there is none instead of a bare "n/a", and gives no wing loading.
#[test]
fn a_drag_only_body_has_no_static_margin_and_says_why() {
    let (dir, file) = drag_quad("margin");
    let (code, out, err) = check(file.to_str().unwrap());
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("static margin: n/a (no lift terms: a body with drag only"),
        "{out}"
    );
    assert!(!out.contains("loading"), "{out}");
    // a wing has both
    let (_, plane, _) = check("plane");
    assert!(
        plane.contains("static margin: 14.0 % of cbar") && plane.contains("loading"),
        "{plane}"
    );
}

/// A VTOL (aerodynamics and lift rotors) gets its hover figures too, with the command that
/// asks for its hover: without --airspeed its trim is the cruise its file gives.
#[test]
fn a_vtol_gets_its_hover_figures_and_the_hover_command() {
    for name in ["quadplane", "tiltrotor"] {
        let (code, out, err) = check(name);
        assert_eq!(code, Some(0), "{err}");
        assert!(
            out.contains(&format!("(`sixdof trim {name} --airspeed 0`): 4 motors at")),
            "{name}: {out}"
        );
    }
}
