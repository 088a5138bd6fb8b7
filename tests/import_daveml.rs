//! `sixdof import daveml` (src/import/) on NASA's F-16 models (tests/data/daveml/F16/): every
//! check case of every file passes, the airframe it writes is airframes/f16.toml, and that
//! airframe's aerodynamics, flown through sixdof's SI variables, give the check cases'
//! coefficients; what the importer does not support is refused by element and line.

mod common;

use sixdof::aero::{self, AeroInput, Deflections};
use sixdof::frames::Vec3;
use sixdof::import::daveml::Model;
use std::process::Command;

const FILES: [&str; 5] = [
    "F16_aero.dml",
    "F16_inertia.dml",
    "F16_prop.dml",
    "F16_control.dml",
    "F16_gnc.dml",
];

/// The source line airframes/f16.toml was written with.
const SOURCE: &str = "NASA NESC F-16 models (E. B. Jackson, NASA Langley; NASA/TM-2015-218675), nasa/simupy-flight @70754e6 NESC_data/All_models/F16_package (NASA Open Source Agreement 1.3): tests/data/daveml/F16/README.md";

fn dml(name: &str) -> String {
    common::path(&format!("tests/data/daveml/F16/{name}"))
        .display()
        .to_string()
}

fn import(files: &[String], out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["import", "daveml"])
        .args(files)
        .args([
            "--set",
            "vrsPositionOfCM=25",
            "--name",
            "f16",
            "--source",
            SOURCE,
            "--out",
        ])
        .arg(out)
        .output()
        .expect("runs sixdof")
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sixdof-import-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 16 static shots of F16_aero.dml (144 outputs) and the 9 of F16_prop.dml (54 outputs)
/// all pass within the tolerance each gives (1e-6 and 1e-5); the files without check cases
/// are read in full; and the airframe written is byte for byte the shipped airframes/f16.toml.
#[test]
fn every_check_case_passes_and_the_shipped_airframe_is_what_the_import_writes() {
    let dir = scratch("f16");
    let out = dir.join("f16.toml");
    let files: Vec<String> = FILES.iter().map(|f| dml(f)).collect();
    let run = import(&files, &out);
    let report = String::from_utf8_lossy(&run.stdout).into_owned();
    eprintln!("{report}{}", String::from_utf8_lossy(&run.stderr));
    assert!(run.status.success());
    assert!(
        report.contains("F16_aero.dml")
            && report.contains("16 check cases, 144 outputs checked, 0 outside tolerance"),
        "{report}"
    );
    assert!(
        report.contains("9 check cases, 54 outputs checked, 0 outside tolerance"),
        "{report}"
    );
    let written = std::fs::read_to_string(&out).expect("written");
    let shipped = std::fs::read_to_string(common::path("airframes/f16.toml")).expect("shipped");
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        written == shipped,
        "airframes/f16.toml is not what `sixdof import daveml` writes now"
    );
    // and the check cases are what they say: each output against its value, independently
    for f in ["F16_aero.dml", "F16_prop.dml"] {
        let m = Model::parse(f, &std::fs::read_to_string(dml(f)).unwrap()).unwrap();
        let results = m.run_checks().unwrap();
        assert!(!results.is_empty());
        assert!(results.iter().all(|r| r.passed()), "{f}");
    }
}

/// The imported airframe's aerodynamics at each check case of F16_aero.dml, the inputs given
/// in SI (ft/s to m/s, deg to rad) and flown through sixdof's aero model: the body-axis
/// force coefficients qbar S (CX, CY, CZ) and the moment coefficients about the moment
/// reference centre within the file's tolerance, 1e-6.
#[test]
fn the_imported_aerodynamics_give_the_check_cases_through_si_inputs() {
    let f16 = sixdof::airframe::resolve("airframes/f16.toml", &common::path("")).expect("f16");
    let model = f16.aero.as_ref().expect("aero");
    let m = Model::parse(
        "F16_aero.dml",
        &std::fs::read_to_string(dml("F16_aero.dml")).unwrap(),
    )
    .unwrap();
    let ft = 0.3048;
    let mut worst: f64 = 0.0;
    for shot in &m.shots {
        let input = |n: &str| shot.inputs.iter().find(|s| s.name == n).expect(n).value;
        let (vt, a, b) = (
            input("trueAirspeed") * ft,
            input("angleOfAttack").to_radians(),
            input("angleOfSideslip").to_radians(),
        );
        let rho = 1.0;
        let out = aero::forces(
            model,
            &AeroInput {
                v_air_b: Vec3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos()) * vt,
                omega_b: Vec3::new(
                    input("bodyAngularRate_Roll"),
                    input("bodyAngularRate_Pitch"),
                    input("bodyAngularRate_Yaw"),
                ),
                alpha_dot_rps: 0.0,
                density_kgpm3: rho,
                speed_of_sound_mps: 340.0,
                deflections: Deflections {
                    elevator_rad: input("elevatorDeflection").to_radians(),
                    aileron_rad: input("aileronDeflection").to_radians(),
                    rudder_rad: input("rudderDeflection").to_radians(),
                    ..Deflections::default()
                },
                altitude_m: 3000.0,
                channels: &[],
                surface_rad: &[],
            },
        );
        let qs = 0.5 * rho * vt * vt * model.s_ref_m2();
        let ours = [
            ("aeroBodyForceCoefficient_X", out.force_b.x / qs),
            ("aeroBodyForceCoefficient_Y", out.force_b.y / qs),
            ("aeroBodyForceCoefficient_Z", out.force_b.z / qs),
            ("aeroBodyMomentCoefficient_Roll", out.croll),
            ("aeroBodyMomentCoefficient_Pitch", out.cm),
            ("aeroBodyMomentCoefficient_Yaw", out.cn),
        ];
        for (name, got) in ours {
            let o = shot.outputs.iter().find(|o| o.name == name).expect(name);
            let err = (got - o.value).abs();
            worst = worst.max(err);
            assert!(
                err <= o.tol.unwrap_or(0.0),
                "shot {:?}: {name} = {got}, expected {} within {:?}",
                shot.name,
                o.value,
                o.tol
            );
        }
    }
    eprintln!(
        "F-16 aero through SI inputs: worst error {worst:.2e} over {} shots",
        m.shots.len()
    );
    assert_eq!(m.shots.len(), 16);
}

/// The mass properties, converted: 637.1595 slug = 9298.64 kg, Ixx 9496 slug ft^2 = 12874.8
/// kg m^2, Ixz 982 slug ft^2; the CG at 25 % MAC is 0.1 x 11.32 ft ahead of the moment
/// reference centre (35 % MAC), so the reference point is 0.34503 m behind it.
#[test]
fn the_mass_properties_are_stevens_and_lewis_in_si() {
    let f16 = sixdof::airframe::resolve("airframes/f16.toml", &common::path("")).expect("f16");
    let (slug, slugft2, ft) = (14.593902937206364, 1.3558179483314004, 0.3048);
    assert!((f16.mass.mass_kg - 637.1595 * slug).abs() < 1e-9);
    let i = f16.mass.inertia_kgm2;
    assert!((i[(0, 0)] - 9496.0 * slugft2).abs() < 1e-9);
    assert!((i[(1, 1)] - 55814.0 * slugft2).abs() < 1e-9);
    assert!((i[(2, 2)] - 63100.0 * slugft2).abs() < 1e-9);
    assert!(
        (i[(0, 2)] + 982.0 * slugft2).abs() < 1e-9,
        "Ixz enters negated: {i}"
    );
    let text = std::fs::read_to_string(common::path("airframes/f16.toml")).unwrap();
    let mrc = -0.1 * 11.32 * ft;
    assert!(
        text.contains(&format!("moment_ref_m = [{mrc:?}, 0.0, 0.0]")),
        "{mrc}"
    );
}

fn error_of(dml_text: &str) -> String {
    let dir = scratch("bad");
    let file = dir.join("bad.dml");
    std::fs::write(&file, dml_text).unwrap();
    let out = dir.join("bad.toml");
    let run = import(&[file.display().to_string()], &out);
    let err = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(!run.status.success(), "{err}");
    assert!(!out.exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).ok();
    err
}

/// An element the importer does not support is an error naming it and its line, never a
/// silent zero; so is a MathML operator it does not know.
#[test]
fn unsupported_elements_are_refused_by_name_and_line() {
    let head = "<?xml version=\"1.0\"?>\n<DAVEfunc xmlns=\"http://daveml.org/2010/DAVEML\">\n<fileHeader name=\"t\"/>\n";
    let err = error_of(&format!(
        "{head}<variableDef name=\"x\" varID=\"x\" units=\"nd\"><isInput/></variableDef>\n<ungriddedTableDef name=\"u\"/>\n</DAVEfunc>\n"
    ));
    assert!(
        err.contains("bad.dml:5:") && err.contains("<ungriddedTableDef> is not supported"),
        "{err}"
    );
    let err = error_of(&format!(
        "{head}<variableDef name=\"x\" varID=\"x\" units=\"nd\"><isInput/></variableDef>\n<variableDef name=\"y\" varID=\"y\" units=\"nd\">\n<calculation><math><apply><factorial/><ci>x</ci></apply></math></calculation>\n</variableDef>\n</DAVEfunc>\n"
    ));
    assert!(
        err.contains("bad.dml:6:") && err.contains("<factorial> is not supported"),
        "{err}"
    );
    let err = error_of(&format!(
        "{head}<variableDef name=\"s\" varID=\"s\" units=\"nd\"><isState/></variableDef>\n</DAVEfunc>\n"
    ));
    assert!(
        err.contains("bad.dml:4:") && err.contains("<isState>"),
        "{err}"
    );
}

/// A check case the model does not reproduce fails the import and says which.
#[test]
fn a_failing_check_case_fails_the_import() {
    let text = std::fs::read_to_string(dml("F16_prop.dml")).unwrap();
    let bad = text.replacen(
        "<signalValue>1060.0</signalValue>",
        "<signalValue>1061.0</signalValue>",
        1,
    );
    assert_ne!(bad, text);
    let err = error_of(&bad);
    assert!(
        err.contains("outside their tolerance") && err.contains("thrustBodyForce_X"),
        "{err}"
    );
}

/// A model whose six coefficients are its inputs, declared in the units the F-16 does not
/// use: altitude in ft, dynamic pressure in lbf/ft^2, airspeed in m/s, the angles in rad
/// and the pitch rate in deg/s.
fn units_model() -> String {
    let input = |name: &str, id: &str, units: &str| {
        format!(
            "<variableDef name=\"{name}\" varID=\"{id}\" units=\"{units}\"><isInput/></variableDef>\n"
        )
    };
    let output = |name: &str, id: &str, of: &str| {
        format!(
            "<variableDef name=\"{name}\" varID=\"{id}\" units=\"nd\"><calculation><math><ci>{of}</ci></math></calculation><isOutput/></variableDef>\n"
        )
    };
    let constant = |name: &str, id: &str, units: &str, v: f64| {
        format!(
            "<variableDef name=\"{name}\" varID=\"{id}\" units=\"{units}\" initialValue=\"{v}\"/>\n"
        )
    };
    [
        "<?xml version=\"1.0\"?>\n<DAVEfunc xmlns=\"http://daveml.org/2010/DAVEML\">\n<fileHeader name=\"units\"/>\n".to_string(),
        input("altitudeMSL", "h", "ft"),
        input("dynamicPressure", "qbar", "lbf_ft2"),
        input("trueAirspeed", "vt", "m_s"),
        input("angleOfAttack", "alpha", "rad"),
        input("bodyAngularRate_Pitch", "q", "deg_s"),
        input("angleOfSideslip", "beta", "rad"),
        constant("referenceWingArea", "sref", "ft2", 100.0),
        constant("referenceWingSpan", "bspan", "ft", 20.0),
        constant("referenceWingChord", "cbar", "ft", 5.0),
        output("aeroBodyForceCoefficient_X", "cx", "h"),
        output("aeroBodyForceCoefficient_Y", "cy", "qbar"),
        output("aeroBodyForceCoefficient_Z", "cz", "vt"),
        output("aeroBodyMomentCoefficient_Roll", "cl", "alpha"),
        output("aeroBodyMomentCoefficient_Pitch", "cm", "q"),
        output("aeroBodyMomentCoefficient_Yaw", "cn", "beta"),
        "</DAVEfunc>\n".to_string(),
    ]
    .concat()
}

/// Each flight input is converted once, from sixdof's SI variable to the unit the file
/// declares, whichever of the units the importer accepts it declares: flown through sixdof's
/// aero model at 3000 m, 60 m/s, rho 1 kg/m^3, alpha 0.1 rad, beta 0.05 rad, q 0.2 rad/s, the
/// coefficients give back 3000 / 0.3048 ft, 1800 Pa / 47.880259 Pa per lbf/ft^2 (1 lbf =
/// 0.45359237 kg x 9.80665 m/s^2, 1 ft = 0.3048 m: NIST SP 811), 60 m/s, the angles in rad
/// and q in deg/s, to 1e-12 relative (the conversion's rounding).
#[test]
fn inputs_in_other_units_are_converted_from_si_at_the_import() {
    let dir = scratch("units");
    let (aero_file, mass_file) = (dir.join("units_aero.dml"), dir.join("units_mass.dml"));
    std::fs::write(&aero_file, units_model()).unwrap();
    std::fs::write(
        &mass_file,
        "<?xml version=\"1.0\"?>\n<DAVEfunc xmlns=\"http://daveml.org/2010/DAVEML\">\n<fileHeader name=\"mass\"/>\n<variableDef name=\"totalMass\" varID=\"m\" units=\"slug\" initialValue=\"10\"><isOutput/></variableDef>\n<variableDef name=\"bodyMomentOfInertia_Roll\" varID=\"ixx\" units=\"slugft2\" initialValue=\"100\"><isOutput/></variableDef>\n<variableDef name=\"bodyMomentOfInertia_Pitch\" varID=\"iyy\" units=\"slugft2\" initialValue=\"200\"><isOutput/></variableDef>\n<variableDef name=\"bodyMomentOfInertia_Yaw\" varID=\"izz\" units=\"slugft2\" initialValue=\"250\"><isOutput/></variableDef>\n</DAVEfunc>\n",
    )
    .unwrap();
    let out = dir.join("units.toml");
    let run = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["import", "daveml"])
        .arg(&aero_file)
        .arg(&mass_file)
        .args(["--name", "units", "--out"])
        .arg(&out)
        .output()
        .expect("runs sixdof");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let vehicle = sixdof::airframe::resolve(out.to_str().unwrap(), std::path::Path::new("."))
        .expect("the imported airframe loads");
    std::fs::remove_dir_all(&dir).ok();
    let model = vehicle.aero.as_ref().expect("aero");
    let (h, vt, rho, alpha, beta, q) = (3000.0, 60.0, 1.0, 0.1_f64, 0.05_f64, 0.2_f64);
    let out = aero::forces(
        model,
        &AeroInput {
            v_air_b: Vec3::new(
                alpha.cos() * beta.cos(),
                beta.sin(),
                alpha.sin() * beta.cos(),
            ) * vt,
            omega_b: Vec3::new(0.0, q, 0.0),
            alpha_dot_rps: 0.0,
            density_kgpm3: rho,
            speed_of_sound_mps: 340.0,
            deflections: Deflections::default(),
            altitude_m: h,
            channels: &[],
            surface_rad: &[],
        },
    );
    let qbar = 0.5 * rho * vt * vt;
    let qs = qbar * model.s_ref_m2();
    let (ft, lbf) = (0.3048, 0.45359237 * 9.80665);
    for (what, got, expected) in [
        ("altitude, ft", out.force_b.x / qs, h / ft),
        (
            "dynamic pressure, lbf/ft^2",
            out.force_b.y / qs,
            qbar / (lbf / (ft * ft)),
        ),
        ("true airspeed, m/s", out.force_b.z / qs, vt),
        ("angle of attack, rad", out.croll, alpha),
        ("pitch rate, deg/s", out.cm, q.to_degrees()),
        ("angle of sideslip, rad", out.cn, beta),
    ] {
        assert!(
            (got - expected).abs() <= 1e-12 * expected.abs(),
            "{what}: the model read {got}, expected {expected}"
        );
    }
}
