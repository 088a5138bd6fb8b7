//! Airframe variants (`extends = "BASE"`, src/airframe/extends.rs): a variant is its base
//! with its own tables merged key by key over the base's and every other value replacing
//! the base's; unknown keys are still rejected and every error names the file, line and
//! key of the file that writes the key.

use sixdof::airframe::{Vehicle, builtin};
use std::path::{Path, PathBuf};

/// A scratch directory of its own for each test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sixdof-extends-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

/// The built-in quadx_rangefinder is quadx (the same mass, propulsors, gear, ArduPilot map,
/// IMU and the rest of its sensors) plus the rangefinder its file adds.
#[test]
fn quadx_rangefinder_is_quadx_plus_a_rangefinder() {
    let quadx = Vehicle::from_toml("quadx", builtin("quadx").unwrap()).unwrap();
    let v = Vehicle::from_toml("q", builtin("quadx_rangefinder").unwrap()).unwrap();
    assert_eq!(v.name, "quadx_rangefinder");
    assert_eq!(v.mass.mass_kg, quadx.mass.mass_kg);
    assert_eq!(v.mass.inertia_kgm2, quadx.mass.inertia_kgm2);
    assert_eq!(v.propulsors.len(), 4);
    assert_eq!(
        format!("{:?}", v.propulsors),
        format!("{:?}", quadx.propulsors)
    );
    assert_eq!(format!("{:?}", v.ground), format!("{:?}", quadx.ground));
    let mut sensors = v.sensors.clone();
    let rf = sensors.rangefinder.take().expect("a rangefinder");
    assert_eq!(sensors, quadx.sensors);
    assert_eq!(rf.position_b_m, [-0.00048, 0.0, 0.05088]);
    assert_eq!(rf.beam_b, [0.0, 0.0, 1.0]);
}

/// A table merges into the base's key by key; an array (of tables too) replaces the base's.
#[test]
fn tables_merge_and_arrays_of_tables_replace() {
    let d = dir("merge");
    let p = write(
        &d,
        "v.toml",
        "extends = \"quadx\"\nname = \"v\"\n[mass]\nmass_kg = 2.0\n\
         [[propulsors]]\nkind = \"rotor\"\nname = \"one\"\nchannel = 0\n\
         position_m = [0.0, 0.0, -0.1]\naxis = [0.0, 0.0, -1.0]\nspin = \"ccw\"\n\
         thrust_coefficient_n_per_rad2ps2 = 5.84e-6\nmoment_coefficient_m = 0.06\n\
         max_speed_radps = 1100.0\ntime_constant_up_s = 0.0125\ntime_constant_down_s = 0.025\n\
         [ardupilot]\nservo_channels = [{ servo = 1, channel = 0 }]\n",
    );
    let v = Vehicle::load(&p).unwrap_or_else(|e| panic!("{e}"));
    let quadx = Vehicle::from_toml("quadx", builtin("quadx").unwrap()).unwrap();
    assert_eq!(v.mass.mass_kg, 2.0, "the variant's key");
    assert_eq!(
        v.mass.inertia_kgm2, quadx.mass.inertia_kgm2,
        "the base's keys of the same table"
    );
    assert_eq!(v.propulsors.len(), 1, "[[propulsors]] replaced whole");
    assert_eq!(
        v.ardupilot.unwrap().routes().len(),
        1,
        "an array replaced whole"
    );
}

/// A relative base path resolves against the variant's directory, and a variant may be a
/// base: each file's own keys win over those below it.
#[test]
fn a_chain_of_files_resolves_relative_to_each_file() {
    let d = dir("chain");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    write(
        &d,
        "sub/heavy.toml",
        "extends = \"quadx\"\n[mass]\nmass_kg = 1.7\nixx_kgm2 = 0.04\n",
    );
    let p = write(
        &d,
        "top.toml",
        "extends = \"sub/heavy.toml\"\nname = \"top\"\n[mass]\nmass_kg = 1.8\n",
    );
    let v = Vehicle::load(&p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((v.name.as_str(), v.mass.mass_kg), ("top", 1.8));
    assert_eq!(v.mass.inertia_kgm2[(0, 0)], 0.04);
}

/// An unknown key is rejected at its line in the variant, with the usual suggestion.
#[test]
fn an_unknown_key_is_located_in_the_variant() {
    let d = dir("unknown");
    let p = write(
        &d,
        "v.toml",
        "extends = \"quadx\"\n\n[sensors.rangefinder]\nmax_rnge_m = 10.0\n",
    );
    let e = Vehicle::load(&p).unwrap_err();
    assert_eq!(e.file, p.display().to_string());
    assert_eq!((e.line, e.column), (4, 1));
    assert_eq!(e.key, "sensors.rangefinder.max_rnge_m");
    assert!(e.message.contains("did you mean `max_range_m`"), "{e}");
}

/// A key missing from an array of tables the variant replaced is the variant's error,
/// though the base writes that key in its own array.
#[test]
fn an_error_under_a_replaced_array_is_the_variants() {
    let d = dir("array");
    let p = write(
        &d,
        "v.toml",
        "extends = \"quadx\"\n[[propulsors]]\nkind = \"rotor\"\nname = \"one\"\nchannel = 0\n\
         position_m = [0.0, 0.0, -0.1]\naxis = [0.0, 0.0, -1.0]\nspin = \"ccw\"\n\
         thrust_coefficient_n_per_rad2ps2 = 5.84e-6\nmoment_coefficient_m = 0.06\n\
         max_speed_radps = 1100.0\ntime_constant_up_s = -1.0\ntime_constant_down_s = 0.025\n",
    );
    let e = Vehicle::load(&p).unwrap_err();
    assert_eq!(e.file, p.display().to_string(), "{e}");
    assert_eq!(e.key, "propulsors[0].time_constant_up_s", "{e}");
    assert_eq!(e.line, 12, "{e}");
}

/// A bad value is located where it is written: in the variant when the variant writes it,
/// in the base file when the base does.
#[test]
fn a_bad_value_is_located_in_the_file_that_writes_it() {
    let d = dir("bad");
    write(
        &d,
        "base.toml",
        "extends = \"quadx\"\n[mass]\nmass_kg = -1.0\n",
    );
    let p = write(&d, "v.toml", "extends = \"base.toml\"\nname = \"v\"\n");
    let e = Vehicle::load(&p).unwrap_err();
    assert!(e.file.ends_with("base.toml"), "{e}");
    assert_eq!((e.line, e.key.as_str()), (3, "mass.mass_kg"));
    let p = write(
        &d,
        "w.toml",
        "extends = \"base.toml\"\n[mass]\nmass_kg = -2.0\n",
    );
    let e = Vehicle::load(&p).unwrap_err();
    assert!(e.file.ends_with("w.toml"), "{e}");
    assert_eq!((e.line, e.column), (3, 11));
}

/// `extends` itself: not a string, an unknown base, a cycle: each at the `extends` key.
#[test]
fn a_bad_extends_is_located_at_the_key() {
    let d = dir("extends");
    let cases = [
        ("n.toml", "name = \"x\"\nextends = 3\n", "must be a string"),
        (
            "u.toml",
            "name = \"x\"\nextends = \"quadz\"\n",
            "unknown airframe `quadz`",
        ),
        ("c.toml", "name = \"x\"\nextends = \"c.toml\"\n", "a cycle"),
    ];
    for (file, text, says) in cases {
        let p = write(&d, file, text);
        let e = Vehicle::load(&p).unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (2, "extends"), "{e}");
        assert!(e.message.contains(says), "{e}");
    }
}
