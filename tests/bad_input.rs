//! Bad airframe files: every error names file, line, column and key, says what was expected,
//! and nothing panics. Specification: the contract of `sixdof::config` (every error names
//! file, line, column and key and says what was expected; exit code 2; never a panic) and
//! the module documentation of `sixdof::config` and `sixdof::mass`.
//!
//! Texts are built from one valid fixture by single, asserted replacements, so each test
//! changes exactly one thing. Files loaded by path live in `tests/data/bad/`.

use sixdof::airframe::Vehicle;
use sixdof::config::ConfigError;
use std::path::Path;

/// Label the in-memory texts carry in messages.
const LABEL: &str = "airframes/quadx.toml";

/// A valid airframe: a 1.5 kg quadrotor. Line numbers below refer to this text.
const VALID: &str = "\
# Test fixture: a 1.5 kg quadrotor.
name = \"quadx\"
source = \"tests/bad_input.rs fixture\"

[mass]
mass_kg = 1.5
ixx_kgm2 = 0.029
iyy_kgm2 = 0.029
izz_kgm2 = 0.055
";

/// VALID with `from` replaced by `to` (which must occur exactly once).
fn with(from: &str, to: &str) -> String {
    assert_eq!(VALID.matches(from).count(), 1, "fixture edit `{from}`");
    VALID.replace(from, to)
}

fn error_of(text: &str) -> ConfigError {
    Vehicle::from_toml(LABEL, text).expect_err("the airframe must be rejected")
}

/// The absolute path of a file under tests/data/bad/.
fn bad_file(name: &str) -> String {
    format!("{}/tests/data/bad/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_valid_fixture_loads() {
    // Positive control: every other test differs from this text by one edit.
    let vehicle = Vehicle::from_toml(LABEL, VALID).expect("valid fixture");
    assert_eq!(vehicle.mass.mass_kg, 1.5);
    assert_eq!(vehicle.mass.inertia_kgm2[(2, 2)], 0.055);
}

#[test]
fn unknown_key_in_mass_is_rejected_at_its_line_with_a_suggestion() {
    let e = error_of(&with("mass_kg = 1.5", "mas_kg = 1.5"));
    assert_eq!(e.file, LABEL);
    assert_eq!((e.line, e.column), (6, 1));
    assert_eq!(e.key, "mass.mas_kg");
    assert!(
        e.message
            .starts_with("unknown field `mas_kg`, expected one of `mass_kg`, "),
        "{e}"
    );
    assert!(e.message.ends_with("(did you mean `mass_kg`?)"), "{e}");
}

#[test]
fn unknown_top_level_key_is_rejected() {
    let e = error_of(&with("\n[mass]", "colour = \"red\"\n[mass]"));
    assert_eq!((e.line, e.column), (4, 1));
    assert_eq!(e.key, "colour");
    assert!(
        e.message
            .contains("unknown field `colour`, expected one of `name`, `source`, `mass`"),
        "{e}"
    );
}

#[test]
fn negative_mass_is_rejected_at_its_value() {
    let e = error_of(&with("mass_kg = 1.5", "mass_kg = -1.5"));
    assert_eq!((e.line, e.column), (6, 11));
    assert_eq!(e.key, "mass.mass_kg");
    assert_eq!(e.message, "must be a finite number > 0 (got -1.5)");
}

#[test]
fn zero_mass_is_rejected() {
    let e = error_of(&with("mass_kg = 1.5", "mass_kg = 0.0"));
    assert_eq!((e.line, e.key.as_str()), (6, "mass.mass_kg"));
    assert!(e.message.contains("> 0 (got 0)"), "{e}");
}

#[test]
fn nan_mass_is_rejected() {
    // TOML 1.0 has `nan`; it must not slip through a `> 0` comparison.
    let e = error_of(&with("mass_kg = 1.5", "mass_kg = nan"));
    assert_eq!((e.line, e.key.as_str()), (6, "mass.mass_kg"));
    assert!(e.message.contains("finite number > 0 (got NaN)"), "{e}");
}

#[test]
fn product_of_inertia_beyond_its_bound_is_not_positive_definite() {
    // |Ixz| = 0.05 > sqrt(Ixx Izz) = sqrt(0.029 * 0.055) = 0.03994: the x-z 2x2 minor is
    // negative, so the tensor has a negative eigenvalue.
    let e = error_of(&with(
        "izz_kgm2 = 0.055\n",
        "izz_kgm2 = 0.055\nixz_kgm2 = 0.05\n",
    ));
    assert_eq!((e.line, e.column), (10, 12));
    assert_eq!(e.key, "mass.ixz_kgm2");
    assert!(
        e.message
            .starts_with("inertia tensor is not positive definite (eigenvalues -"),
        "{e}"
    );
    assert!(
        e.message
            .contains("expected |ixz_kgm2| < sqrt(ixx_kgm2 * izz_kgm2) = 0.0399375"),
        "{e}"
    );
}

#[test]
fn tensor_not_positive_definite_without_one_culprit_points_at_the_mass_table() {
    // Unit moments, all products 0.8: every 2x2 minor is positive (0.8 < 1) but the
    // eigenvalues are 1.8, 1.8 and 1 - 2 * 0.8 = -0.6.
    let text = with(
        "ixx_kgm2 = 0.029\niyy_kgm2 = 0.029\nizz_kgm2 = 0.055\n",
        "ixx_kgm2 = 1.0\niyy_kgm2 = 1.0\nizz_kgm2 = 1.0\n\
         ixy_kgm2 = 0.8\nixz_kgm2 = 0.8\niyz_kgm2 = 0.8\n",
    );
    let e = error_of(&text);
    assert_eq!((e.line, e.column), (5, 1));
    assert_eq!(e.key, "mass");
    assert!(
        e.message
            .starts_with("inertia tensor is not positive definite (eigenvalues -0.6, 1.8, 1.8"),
        "{e}"
    );
}

#[test]
fn principal_moments_violating_the_triangle_inequality_are_rejected() {
    // Ixx + Iyy = 0.058 < Izz = 0.1: no mass distribution has these moments.
    let e = error_of(&with("izz_kgm2 = 0.055", "izz_kgm2 = 0.1"));
    assert_eq!((e.line, e.column), (9, 12));
    assert_eq!(e.key, "mass.izz_kgm2");
    assert!(
        e.message.starts_with(
            "principal moments violate the triangle inequality: I1 + I2 = 0.029 + 0.029 = \
             0.058 < I3 = 0.1 kg m^2"
        ),
        "{e}"
    );
}

#[test]
fn thin_plate_on_the_triangle_equality_is_accepted() {
    // Flat plate in the x-y plane: Izz = Ixx + Iyy exactly (perpendicular-axis theorem),
    // the boundary of the triangle inequality, which a real body can reach.
    let text = with("izz_kgm2 = 0.055", "izz_kgm2 = 0.058");
    assert!(Vehicle::from_toml(LABEL, &text).is_ok());
}

#[test]
fn string_where_a_number_goes_is_a_type_error() {
    let e = error_of(&with("mass_kg = 1.5", "mass_kg = \"heavy\""));
    assert_eq!((e.line, e.column), (6, 11));
    assert_eq!(e.key, "mass.mass_kg");
    assert_eq!(e.message, "invalid type: string \"heavy\", expected f64");
}

#[test]
fn malformed_toml_names_the_line_and_the_nearest_key() {
    let e = error_of(&with("iyy_kgm2 = 0.029", "iyy_kgm2 0.029"));
    assert_eq!((e.line, e.column), (8, 10));
    assert_eq!(e.key, "mass.iyy_kgm2");
    assert_eq!(e.message, "key with no value, expected `=`");
}

#[test]
fn unclosed_array_is_blamed_on_its_key_where_the_parser_stops() {
    // Arrays may span lines, so the parser first fails on the next line (8), where a comma
    // or `]` was expected; the key is still the one whose array is open.
    let e = error_of(&with("ixx_kgm2 = 0.029", "ixx_kgm2 = [0.029"));
    assert_eq!((e.line, e.column), (8, 1));
    assert_eq!(e.key, "mass.ixx_kgm2");
    assert_eq!(
        e.message,
        "missing comma between array elements, expected `,`"
    );
}

#[test]
fn a_number_where_the_mass_table_goes_is_rejected() {
    let text = with(
        "[mass]\nmass_kg = 1.5\nixx_kgm2 = 0.029\niyy_kgm2 = 0.029\nizz_kgm2 = 0.055\n",
        "mass = 3\n",
    );
    let e = error_of(&text);
    assert_eq!((e.line, e.column), (5, 8));
    assert_eq!(e.key, "mass");
    assert_eq!(e.message, "invalid type: integer `3`, expected a table");
}

#[test]
fn a_table_where_a_number_goes_is_rejected() {
    let e = error_of(&with("mass_kg = 1.5", "mass_kg = { value = 1.5 }"));
    assert_eq!((e.line, e.key.as_str()), (6, "mass.mass_kg"));
    assert!(
        e.message.contains("invalid type: table, expected f64"),
        "{e}"
    );
}

/// A schema with the shapes the airframe stub lacks (fixed-length arrays, arrays of
/// tables), to test `config::from_str` on them directly.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Shapes {
    sensor: Sensor,
    #[serde(default)]
    rotor: Vec<Rotor>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Sensor {
    position_m: [f64; 3],
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Rotor {
    arm_m: f64,
}

fn shapes_error(text: &str) -> ConfigError {
    sixdof::config::from_str::<Shapes>("shapes.toml", text).expect_err("must be rejected")
}

#[test]
fn array_of_the_wrong_length_is_rejected() {
    let e = shapes_error("[sensor]\nposition_m = [0.1, 0.2]\n");
    assert_eq!((e.line, e.column), (2, 14));
    assert_eq!(e.key, "sensor.position_m");
    assert_eq!(e.message, "invalid length 2, expected an array of length 3");
}

#[test]
fn wrong_type_inside_an_array_names_the_element() {
    let e = shapes_error("[sensor]\nposition_m = [0.1, 0.2, \"up\"]\n");
    assert_eq!((e.line, e.column), (2, 25));
    assert_eq!(e.key, "sensor.position_m[2]");
    assert_eq!(e.message, "invalid type: string \"up\", expected f64");
}

#[test]
fn error_in_an_array_of_tables_names_the_entry_index() {
    let text = "[sensor]\nposition_m = [0, 0, 0]\n\
                [[rotor]]\narm_m = 0.2\n\
                [[rotor]]\narm_mm = 200\n";
    let e = shapes_error(text);
    assert_eq!((e.line, e.column), (6, 1));
    assert_eq!(e.key, "rotor[1].arm_mm");
    assert!(e.message.contains("(did you mean `arm_m`?)"), "{e}");
    // A missing key in that entry is reported at its own [[rotor]] header.
    let e = shapes_error(&text.replace("arm_mm = 200\n", ""));
    assert_eq!((e.line, e.key.as_str()), (5, "rotor[1].arm_m"));
    assert_eq!(
        e.message,
        "missing required key `arm_m` in table `rotor[1]`"
    );
}

#[test]
fn missing_key_in_an_inline_table_is_reported_at_the_table() {
    let e = shapes_error("sensor = { }\n");
    assert_eq!((e.line, e.column), (1, 10));
    assert_eq!(e.key, "sensor.position_m");
}

#[test]
fn missing_required_key_is_reported_at_its_table_header() {
    let e = error_of(&with("izz_kgm2 = 0.055\n", ""));
    assert_eq!((e.line, e.column), (5, 1));
    assert_eq!(e.key, "mass.izz_kgm2");
    assert_eq!(e.message, "missing required key `izz_kgm2` in table `mass`");
}

#[test]
fn missing_top_level_key_is_reported_at_line_one() {
    let e = error_of(&with("source = \"tests/bad_input.rs fixture\"\n", ""));
    assert_eq!((e.line, e.column), (1, 1));
    assert_eq!(e.key, "source");
    assert_eq!(e.message, "missing required key `source` at the top level");
}

#[test]
fn duplicate_key_is_rejected_at_the_second_definition() {
    let e = error_of(&with("mass_kg = 1.5\n", "mass_kg = 1.5\nmass_kg = 1.6\n"));
    assert_eq!((e.line, e.column), (7, 1));
    assert_eq!(e.key, "mass.mass_kg");
    assert!(e.message.starts_with("duplicate key"), "{e}");
}

#[test]
fn missing_file_is_a_config_error_at_line_zero() {
    let path = bad_file("does_not_exist.toml");
    let e = Vehicle::load(Path::new(&path)).expect_err("no such file");
    assert_eq!(e.file, path);
    assert_eq!((e.line, e.column, e.key.as_str()), (0, 0, ""));
    assert!(
        e.message
            .starts_with("cannot read file: No such file or directory"),
        "{e}"
    );
    assert!(e.is_unreadable());
    assert_eq!(e.to_string(), format!("{path}: {}", e.message));
}

#[test]
fn display_is_file_line_column_key_message() {
    let e = error_of(&with("mass_kg = 1.5", "mass_kg = -1.5"));
    assert_eq!(
        e.to_string(),
        "airframes/quadx.toml:6:11: mass.mass_kg: must be a finite number > 0 (got -1.5)"
    );
}

#[test]
fn file_with_an_unknown_key_names_its_path() {
    let path = bad_file("unknown_key.toml");
    let e = Vehicle::load(Path::new(&path)).expect_err("bad file");
    assert_eq!(e.file, path);
    assert_eq!((e.line, e.column, e.key.as_str()), (7, 1, "mass.mas_kg"));
}

#[test]
fn file_with_a_negative_mass_names_its_path() {
    let path = bad_file("negative_mass.toml");
    let e = Vehicle::load(Path::new(&path)).expect_err("bad file");
    assert_eq!(e.file, path);
    assert_eq!((e.line, e.column, e.key.as_str()), (7, 11, "mass.mass_kg"));
    assert!(e.message.contains("> 0 (got -1.5)"), "{e}");
}

#[test]
fn file_with_a_syntax_error_names_its_path() {
    let path = bad_file("syntax_error.toml");
    let e = Vehicle::load(Path::new(&path)).expect_err("bad file");
    assert_eq!(e.file, path);
    assert_eq!((e.line, e.column, e.key.as_str()), (9, 10, "mass.iyy_kgm2"));
}

#[test]
fn file_with_a_non_positive_definite_tensor_names_its_path() {
    let path = bad_file("not_positive_definite.toml");
    let e = Vehicle::load(Path::new(&path)).expect_err("bad file");
    assert_eq!(e.file, path);
    assert_eq!(
        (e.line, e.column, e.key.as_str()),
        (12, 12, "mass.ixz_kgm2")
    );
    assert!(e.message.contains("not positive definite"), "{e}");
}

/// Deterministic pseudo-random numbers (SplitMix64; Steele, Lea & Flood, OOPSLA 2014).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One mutation of `text`: a byte-level edit kept on character boundaries, or a
/// token-level one (a number replaced by an extreme value, a line duplicated or dropped).
fn mutate(text: &str, rng: &mut SplitMix64) -> String {
    const INSERTS: [&str; 16] = [
        "[", "]", "{", "}", "=", "\"", "'", ".", ",", "#", "\n", "-", "é", "\t", "[[", "\"\"\"",
    ];
    const NUMBERS: [&str; 10] = [
        "nan",
        "inf",
        "-inf",
        "-0.0",
        "1e400",
        "1e-320",
        "99999999999999999999",
        "0x10",
        "1_000",
        "\"1.5\"",
    ];
    let boundaries: Vec<usize> = text
        .char_indices()
        .map(|(i, _)| i)
        .chain([text.len()])
        .collect();
    let at = boundaries[rng.below(boundaries.len())];
    let mut out = text.to_string();
    match rng.below(6) {
        0 => out.insert_str(at, INSERTS[rng.below(INSERTS.len())]),
        1 => {
            let end = boundaries[rng.below(boundaries.len())];
            let (a, b) = (at.min(end), at.max(end));
            out.replace_range(a..b.min(a + 8), "");
        }
        2 => out.truncate(at),
        3 => {
            let numbers = ["1.5", "0.029", "0.055"];
            let from = numbers[rng.below(numbers.len())];
            out = out.replacen(from, NUMBERS[rng.below(NUMBERS.len())], 1);
        }
        4 => {
            let lines: Vec<&str> = text.lines().collect();
            let i = rng.below(lines.len());
            let mut edited = lines.clone();
            edited.insert(i, lines[i]);
            out = edited.join("\n");
        }
        _ => {
            let lines: Vec<&str> = text.lines().collect();
            let i = rng.below(lines.len());
            out = lines
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n");
        }
    }
    out
}

#[test]
fn no_mutation_of_a_valid_file_panics_and_every_error_is_located() {
    let mut rng = SplitMix64(2024);
    let mut rejected = 0;
    for n in 0..60 {
        // Up to three stacked mutations per input.
        let mut text = VALID.to_string();
        for _ in 0..=rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        let result = std::panic::catch_unwind(|| Vehicle::from_toml(LABEL, &text));
        let Ok(result) = result else {
            panic!("mutation {n} panicked on:\n{text}");
        };
        if let Err(e) = result {
            rejected += 1;
            let lines = text.lines().count().max(1);
            assert_eq!(e.file, LABEL, "mutation {n}");
            assert!(
                (1..=lines + 1).contains(&e.line) && e.column >= 1,
                "mutation {n}: {e} for\n{text}"
            );
            assert!(
                !e.message.is_empty() && !e.message.contains('\n'),
                "mutation {n}: {e}"
            );
        }
    }
    // The mutations must exercise the error paths, not just reformat the file.
    assert!(
        rejected >= 30,
        "only {rejected} of 60 mutations were rejected"
    );
}

/// Runs `sixdof check FILE` and returns (exit code, stderr).
fn sixdof_check(path: &str) -> (Option<i32>, String) {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["check", path])
        .output()
        .expect("the sixdof binary runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn cli_check_of_a_negative_mass_exits_2_with_the_located_error() {
    let path = bad_file("negative_mass.toml");
    let (code, stderr) = sixdof_check(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "{path}:7:11: mass.mass_kg: must be a finite number > 0"
        )),
        "{stderr}"
    );
}

#[test]
fn cli_check_of_a_syntax_error_exits_2_with_the_located_error() {
    let path = bad_file("syntax_error.toml");
    let (code, stderr) = sixdof_check(&path);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{path}:9:10: mass.iyy_kgm2: ")),
        "{stderr}"
    );
}

/// A file that cannot be read is an I/O failure (exit 1, as the README's exit codes say),
/// named without a line and column, since no place in it is meant.
#[test]
fn cli_check_of_a_missing_file_exits_1_naming_the_file() {
    let path = bad_file("does_not_exist.toml");
    let (code, stderr) = sixdof_check(&path);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("error: {path}: cannot read file: ")),
        "{stderr}"
    );
}
