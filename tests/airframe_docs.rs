//! docs/airframe.md, the airframe file reference, against the parser it documents
//! (`Vehicle::load`: the serde structs of src/airframe.rs, src/mass.rs, src/aero/,
//! src/propulsion/, src/actuators.rs, src/ground/config.rs, src/launcher.rs, src/sensors/
//! and src/output_map.rs, all `deny_unknown_fields`). The parser is the reference: its
//! "unknown field `x`, expected one of ..." and "unknown variant" messages list what each
//! table accepts (a `[[propulsors]]` entry's list is that of its `kind`), so nothing here
//! repeats the list of keys, and a key added to a struct without a row in the reference
//! fails a test, as does a documented key the parser rejects.
//!
//! The reference's headings name the tables they document: `[mass]`, `[[propulsors]]`,
//! `propulsors.tilt` (an inline table), `aero.<term>` (any coefficient of `[aero]` written
//! as a table), several at once (`propulsors.ct`, `propulsors.cp`), or one kind of an
//! entry (`[[propulsors]]` of `kind = "rotor"`: the keys that kind accepts beyond those
//! every kind does). Each toml block is an airframe file; one may extend another block by
//! its file name (`extends = "x500.toml"`, the block whose `name` is `x500`).

mod reference;

use reference::{
    NOT_A_CHOICE, Row, expected_names, literal_default, parser_choices, quoted_choices, toml_blocks,
};
use sixdof::airframe::Vehicle;
use sixdof::sim::trim::{self, TrimRequest};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use toml::{Table, Value};

const DOC: &str = include_str!("../docs/airframe.md");
const README: &str = include_str!("../README.md");

/// One documented table: the key paths it documents ("" for the top level), the
/// `(key, value)` that picks one kind of entry there, and its rows.
struct Section {
    paths: Vec<String>,
    kind: Option<(String, String)>,
    rows: Vec<Row>,
}

impl Section {
    fn name(&self) -> String {
        match &self.kind {
            Some((k, v)) => format!("{} {k} = {v:?}", self.paths.join(", ")),
            None => self.paths.join(", "),
        }
    }
}

/// The sections of docs/airframe.md: each `## ` or `### ` heading that names tables
/// (`Top level`, or backticked `[path]`, `[[path]]`, `path`, and `key = "value"` for a
/// kind), with the table rows under it. Headings that name none (Conventions, the worked
/// examples) end the section before them.
fn sections() -> Vec<Section> {
    let mut out: Vec<Section> = Vec::new();
    let mut open = false;
    for line in DOC.lines() {
        let heading = line
            .strip_prefix("### ")
            .or_else(|| line.strip_prefix("## "));
        if let Some(h) = heading {
            let mut section = Section {
                paths: Vec::new(),
                kind: None,
                rows: Vec::new(),
            };
            if h == "Top level" {
                section.paths.push(String::new());
            }
            for span in h.split('`').skip(1).step_by(2) {
                if let Some((k, v)) = span.split_once(" = ") {
                    section.kind = Some((k.to_string(), v.trim_matches('"').to_string()));
                } else {
                    let path = span.trim_matches(|c| c == '[' || c == ']');
                    let ok = |c: char| c.is_ascii_lowercase() || "0123456789_.<>".contains(c);
                    if !path.is_empty() && path.chars().all(ok) {
                        section.paths.push(path.to_string());
                    }
                }
            }
            open = !section.paths.is_empty();
            if open {
                out.push(section);
            }
        } else if open && let Some(row) = reference::row(line) {
            out.last_mut().expect("a section").rows.push(row);
        }
    }
    out
}

/// The ```toml blocks of the reference.
fn blocks() -> Vec<String> {
    toml_blocks(DOC)
}

/// The examples as TOML tables.
fn examples() -> Vec<Table> {
    blocks()
        .iter()
        .map(|b| toml::from_str(b).unwrap_or_else(|e| panic!("{e}\n{b}")))
        .collect()
}

/// A directory holding the blocks that have a `name` as `NAME.toml` (so that a block can
/// extend another by its file name), where the text of a test is written to be loaded as
/// a file; removed when dropped.
struct Scratch {
    dir: PathBuf,
    count: AtomicUsize,
}

impl Scratch {
    fn new(test: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!(
            "sixdof-airframe-docs-{test}-{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        for (block, table) in blocks().iter().zip(examples()) {
            if let Some(Value::String(name)) = table.get("name") {
                std::fs::write(dir.join(format!("{name}.toml")), block).expect("write");
            }
        }
        Scratch {
            dir,
            count: AtomicUsize::new(0),
        }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Load `text` as an airframe file of this directory.
    fn parse(&self, text: &str) -> Result<Vehicle, String> {
        let n = self.count.fetch_add(1, Ordering::Relaxed);
        let file = self.dir.join(format!("probe-{n}.toml"));
        std::fs::write(&file, text).expect("write");
        let result = Vehicle::load(&file).map_err(|e| e.to_string());
        std::fs::remove_file(&file).ok();
        result
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

/// Whether segment `seg` of a section path matches key `key` of a table at `parent`: the
/// same name, or a `<placeholder>` for any key that has no section of its own.
fn matches(seg: &str, parent: &str, key: &str, documented: &BTreeSet<String>) -> bool {
    if seg.starts_with('<') {
        !documented.contains(&join(parent, key))
    } else {
        seg == key
    }
}

fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

/// Every table at `path` in `t` (one per element of an array of tables, one per key a
/// placeholder matches), of the kind `kind` when given.
fn tables_at<'a>(
    t: &'a mut Table,
    path: &str,
    kind: Option<&(String, String)>,
    documented: &BTreeSet<String>,
    out: &mut Vec<&'a mut Table>,
) {
    fn walk<'a>(
        t: &'a mut Table,
        parent: &str,
        segs: &[&str],
        kind: Option<&(String, String)>,
        documented: &BTreeSet<String>,
        out: &mut Vec<&'a mut Table>,
    ) {
        let Some((seg, rest)) = segs.split_first() else {
            let of_kind = kind.is_none_or(|(k, v)| t.get(k).and_then(Value::as_str) == Some(v));
            if of_kind {
                out.push(t);
            }
            return;
        };
        for (key, value) in t.iter_mut() {
            if !matches(seg, parent, key, documented) {
                continue;
            }
            let here = join(parent, key);
            match value {
                Value::Table(sub) => walk(sub, &here, rest, kind, documented, out),
                Value::Array(items) => {
                    for v in items {
                        if let Value::Table(sub) = v {
                            walk(sub, &here, rest, kind, documented, out);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let segs: Vec<&str> = if path.is_empty() {
        Vec::new()
    } else {
        path.split('.').collect()
    };
    walk(t, "", &segs, kind, documented, out);
}

/// The tables documented in a reference of their own: the function form of `[aero]`,
/// docs/aero-expressions.md (its variables and example held to the parser by
/// tests/aero_functions.rs). A placeholder does not match them, and they need no section
/// here.
const OWN_REFERENCE: [&str; 2] = ["aero.functions", "aero.tables"];

/// The documented section paths (without kind), and the tables of [`OWN_REFERENCE`]: what
/// a placeholder does not match.
fn documented_paths() -> BTreeSet<String> {
    sections()
        .iter()
        .flat_map(|s| s.paths.iter().cloned())
        .chain(OWN_REFERENCE.iter().map(|p| p.to_string()))
        .collect()
}

/// Each place an example writes a table of `section`: (example, its path, its k-th such
/// table).
fn places(examples: &[Table], section: &Section) -> Vec<(Table, String, usize)> {
    let documented = documented_paths();
    let mut out = Vec::new();
    for e in examples {
        for path in &section.paths {
            let mut e2 = e.clone();
            let mut found = Vec::new();
            tables_at(
                &mut e2,
                path,
                section.kind.as_ref(),
                &documented,
                &mut found,
            );
            let n = found.len();
            out.extend((0..n).map(|k| (e.clone(), path.clone(), k)));
        }
    }
    out
}

/// The example `e` with the `k`-th table of `section` at `path` edited by `f`, as TOML.
fn edited(
    e: &Table,
    section: &Section,
    path: &str,
    k: usize,
    f: impl FnOnce(&mut Table),
) -> String {
    let mut e = e.clone();
    let mut found = Vec::new();
    tables_at(
        &mut e,
        path,
        section.kind.as_ref(),
        &documented_paths(),
        &mut found,
    );
    f(found.swap_remove(k));
    toml::to_string(&e).expect("serialise")
}

/// The `k`-th table of `section` at `path` in `e`.
fn table(e: &Table, section: &Section, path: &str, k: usize) -> Table {
    let mut out = None;
    edited(e, section, path, k, |t| out = Some(t.clone()));
    out.expect("the table")
}

/// Each place `examples` write `key` in a table of `section`.
fn places_of(examples: &[Table], section: &Section, key: &str) -> Vec<(Table, String, usize)> {
    places(examples, section)
        .into_iter()
        .filter(|(e, path, k)| table(e, section, path, *k).contains_key(key))
        .collect()
}

/// The first place `examples` write `key` in a table of `section`.
fn place_of(examples: &[Table], section: &Section, key: &str) -> Option<(Table, String, usize)> {
    places_of(examples, section, key).into_iter().next()
}

/// What the parser accepts in the table of `section` at each place the examples write
/// one: the names its unknown-key error lists, and the keys written there (`extends`,
/// which the variant machinery takes before the structs see the file).
fn accepted_at_each_place(scratch: &Scratch, section: &Section) -> Vec<BTreeSet<String>> {
    let examples = examples();
    let places = places(&examples, section);
    assert!(!places.is_empty(), "no example writes {}", section.name());
    places
        .iter()
        .map(|(e, path, k)| {
            let mut accepted = BTreeSet::new();
            let text = edited(e, section, path, *k, |t| {
                accepted.extend(t.keys().cloned());
                t.insert("zz_not_a_key".into(), Value::Integer(0));
            });
            let err = scratch.parse(&text).err().unwrap_or_default();
            assert!(
                err.contains("unknown field `zz_not_a_key`"),
                "{}: an unknown key is an error: {err}",
                section.name()
            );
            accepted.extend(expected_names(&err));
            accepted
        })
        .collect()
}

/// The base of a variant example, by `extends`: a built-in airframe's text, or the block
/// of the reference with that file name, merged over its own base.
fn base_of(name: &str) -> Table {
    let text = match sixdof::airframe::builtin(name) {
        Some(t) => t.to_string(),
        None => {
            let stem = name.trim_end_matches(".toml");
            let i = examples()
                .iter()
                .position(|e| e.get("name").and_then(Value::as_str) == Some(stem))
                .unwrap_or_else(|| panic!("no block named {stem}"));
            blocks()[i].clone()
        }
    };
    merged(toml::from_str(&text).expect("a base"))
}

/// `example` merged over its base (src/airframe/extends.rs: tables key by key, any other
/// value replaces the base's), `extends` removed: the whole airframe it means.
fn merged(mut example: Table) -> Table {
    fn merge(base: &mut Table, over: Table) {
        for (key, value) in over {
            match (base.get_mut(&key), value) {
                (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
                (_, value) => {
                    base.insert(key, value);
                }
            }
        }
    }
    match example.remove("extends") {
        Some(Value::String(name)) => {
            let mut base = base_of(&name);
            merge(&mut base, example);
            base
        }
        _ => example,
    }
}

/// Every example in the reference loads as an airframe (built, values validated), as
/// written.
#[test]
fn every_toml_example_in_the_reference_loads() {
    let scratch = Scratch::new("load");
    let blocks = blocks();
    assert!(
        blocks.len() >= 20,
        "the reference has its examples ({})",
        blocks.len()
    );
    for block in &blocks {
        if let Err(e) = scratch.parse(block) {
            panic!("{e}\n--- in ---\n{block}");
        }
    }
}

/// Each documented table lists exactly the keys the parser accepts there. A table with
/// kinds (`[[propulsors]]`) documents under its plain heading the keys every kind accepts
/// and under each kind the rest of what that kind accepts. And each key the parser accepts
/// as a table has a section, so a new sub-table cannot go undocumented.
#[test]
fn each_table_documents_exactly_the_keys_the_parser_accepts() {
    let scratch = Scratch::new("keys");
    let sections = sections();
    let paths = documented_paths();
    let examples = examples();
    for s in &sections {
        let documented: BTreeSet<String> = s.rows.iter().map(|r| r.key.clone()).collect();
        let each = accepted_at_each_place(&scratch, s);
        let kinds = sections
            .iter()
            .filter(|o| o.kind.is_some() && o.paths == s.paths)
            .collect::<Vec<_>>();
        let accepted: BTreeSet<String> = match (&s.kind, kinds.is_empty()) {
            // the keys of every kind
            (None, false) => each.iter().skip(1).fold(each[0].clone(), |all, a| &all & a),
            (None, true) => each.iter().flatten().cloned().collect(),
            // one kind's own: what it accepts beyond the plain heading's
            (Some(_), _) => {
                let plain = sections
                    .iter()
                    .find(|o| o.kind.is_none() && o.paths == s.paths)
                    .expect("the plain heading of a kind");
                let common: BTreeSet<String> = plain.rows.iter().map(|r| r.key.clone()).collect();
                each.iter()
                    .flatten()
                    .filter(|k| !common.contains(*k))
                    .cloned()
                    .collect()
            }
        };
        assert_eq!(
            documented,
            accepted,
            "{}: documented keys (left) vs the parser's (right)",
            s.name()
        );
        for (e, path, k) in places(&examples, s) {
            let t = table(&e, s, &path, k);
            for (key, value) in &t {
                let is_table = match value {
                    Value::Table(_) => true,
                    Value::Array(a) => a.iter().any(Value::is_table),
                    _ => false,
                };
                let child = join(&path, key);
                let covered = paths.iter().any(|p| {
                    let segs: Vec<&str> = p.split('.').collect();
                    let child_segs: Vec<&str> = child.split('.').collect();
                    segs.len() == child_segs.len()
                        && segs
                            .iter()
                            .zip(&child_segs)
                            .enumerate()
                            .all(|(i, (seg, c))| {
                                matches(seg, &child_segs[..i].join("."), c, &paths)
                            })
                });
                assert!(!is_table || covered, "[{child}] has no section");
            }
        }
    }
}

/// Every documented key is written in at least one example (of its kind), which loads
/// (the first test), so each key has a working example.
#[test]
fn every_documented_key_has_an_example() {
    let examples = examples();
    for s in sections() {
        for r in &s.rows {
            assert!(
                place_of(&examples, &s, &r.key).is_some(),
                "no example writes {}: {}",
                s.name(),
                r.key
            );
        }
    }
}

/// A key that takes one of a set of strings documents exactly the parser's set (the
/// "unknown variant" error of a value it cannot take lists them); `extends`'s choices are
/// the built-in airframes. Keys without a set of strings document none.
#[test]
fn documented_choices_are_the_parsers() {
    let scratch = Scratch::new("choices");
    let examples = examples();
    let mut enums = 0;
    for s in sections() {
        for r in &s.rows {
            let (e, path, k) = place_of(&examples, &s, &r.key).expect("an example");
            let text = edited(&e, &s, &path, k, |t| {
                t.insert(r.key.clone(), Value::String(NOT_A_CHOICE.into()));
            });
            let err = scratch.parse(&text).err().unwrap_or_default();
            let (parsers, is_enum) = parser_choices(&err, path.is_empty() && r.key == "extends");
            enums += usize::from(is_enum);
            assert_eq!(
                quoted_choices(&r.allowed),
                parsers,
                "{}: {}: {err}",
                s.name(),
                r.key
            );
        }
    }
    // force_axes, moment_axes, mach_correction, cd_polar.lift, the propulsor's kind, the
    // spin of three kinds, the contact's kind, the rangefinder's kind
    assert_eq!(enums, 10, "the string-valued keys were all probed");
}

/// A default written as a TOML value in the reference is the parser's: the vehicle an
/// example builds is the same with the key set to that value as with it left out (in the
/// example merged over its base, so that leaving a key out leaves the default, not the
/// base's value).
#[test]
fn documented_defaults_are_the_parsers() {
    let scratch = Scratch::new("defaults");
    let examples: Vec<Table> = examples().into_iter().map(merged).collect();
    let mut checked = 0;
    for s in sections() {
        for r in &s.rows {
            let d = r.default.as_str();
            let Some(value) = literal_default(d, &format!("{} {}", s.name(), r.key)) else {
                continue; // required, none, or described in words
            };
            // the first place where the default can be written (mach_correction = "none"
            // cannot be where the example writes mach_reference)
            let build = |text: &str| scratch.parse(text).map(|v| format!("{v:?}"));
            let pair = places_of(&examples, &s, &r.key)
                .into_iter()
                .map(|(e, path, k)| {
                    let set = edited(&e, &s, &path, k, |t| {
                        t.insert(r.key.clone(), value.clone());
                    });
                    let unset = edited(&e, &s, &path, k, |t| {
                        t.remove(&r.key);
                    });
                    (build(&set), build(&unset))
                })
                .find(|(set, unset)| set.is_ok() && unset.is_ok())
                .unwrap_or_else(|| panic!("{} {}: no example takes {d}", s.name(), r.key));
            assert!(
                pair.0 == pair.1,
                "{} {}: the documented default {d} is not the parser's",
                s.name(),
                r.key
            );
            checked += 1;
        }
    }
    assert!(checked >= 100, "defaults checked: {checked}");
}

/// The worked quad: the hover command the reference derives by hand (0.7287 at sea level)
/// is what `sixdof check` prints at its 588 m, as the reference says; its body-drag
/// variant trims at 15 m/s with the alpha and commands the reference gives.
#[test]
fn the_worked_quad_hovers_and_flies_as_the_reference_says() {
    let scratch = Scratch::new("quad");
    let x500 = scratch.path("x500.toml");
    let vehicle = Vehicle::load(&x500).expect("x500 loads");
    let figures = sixdof::sim::hover::figures(x500.to_str().unwrap(), &vehicle);
    let hover = figures
        .lines()
        .find(|l| l.starts_with("hover at 588 m"))
        .unwrap_or_else(|| panic!("a hover line: {figures}"));
    let mean: f64 = hover
        .split("mean ")
        .nth(1)
        .and_then(|m| m.split(',').next())
        .and_then(|m| m.parse().ok())
        .expect("a mean");
    let air = sixdof::atmosphere::us1976(588.0, 0.0);
    let sigma = air.density_kgpm3 / sixdof::atmosphere::RHO0_KGPM3;
    let at_588 = format!("at check's 588 m (density ratio {sigma:.4}) {mean:.4} on all");
    assert!(
        DOC.contains(&at_588),
        "the reference states {at_588} ({hover})"
    );
    // the hand figure at sea level, from the file's numbers, and at 588 m with the speed
    // up by 1 / sqrt(sigma) (gravity there is within 0.01 % of g0)
    let (m, kf) = (vehicle.mass.mass_kg, 8.54858e-6);
    let w = (m * 9.80665 / (4.0 * kf)).sqrt();
    let sea_level = format!("u = ({w:.1} - 150) / 850 = {:.4}", (w - 150.0) / 850.0);
    assert!(DOC.contains(&sea_level), "the reference states {sea_level}");
    let u_588 = (w / sigma.sqrt() - 150.0) / 850.0;
    assert!(
        (u_588 - mean).abs() < 2e-4,
        "hand {u_588} vs check's {mean}"
    );

    let drag = scratch.path("x500_drag.toml");
    let world = trim::world_for(drag.to_str().unwrap(), 588.0).expect("x500_drag");
    let t = trim::trim(&world, &TrimRequest::level(Some(15.0)));
    assert!(t.converged, "{}", trim::failure_text(world.vehicle(), &t));
    let said = format!(
        "alpha {:.1} deg, the front motors at {:.3}\nand the rear at {:.3}",
        t.alpha_rad.to_degrees(),
        t.channels[0],
        t.channels[1]
    );
    assert!(DOC.contains(&said), "the reference states the trim: {said}");
    assert!(
        t.alpha_rad.to_degrees() < -15.0,
        "past a fixed wing's range"
    );
}

/// The worked plane is the built-in plane's flight model: at 17 m/s and 1000 m both trim
/// to the same alpha and commands (to the solver's tolerance), the ones the reference
/// states.
#[test]
fn the_worked_plane_trims_as_the_builtin_plane() {
    let scratch = Scratch::new("plane");
    let solve = |airframe: &Path| {
        let world = trim::world_for(airframe.to_str().unwrap(), 1000.0).expect("a world");
        let t = trim::trim(&world, &TrimRequest::level(Some(17.0)));
        assert!(t.converged, "{}", airframe.display());
        t
    };
    let worked = solve(&scratch.path("ultrastick.toml"));
    let builtin = solve(Path::new("plane"));
    assert!((worked.alpha_rad - builtin.alpha_rad).abs() < 1e-9);
    for ch in 0..sixdof::sim::CHANNELS {
        assert!(
            (worked.channels[ch] - builtin.channels[ch]).abs() < 1e-7,
            "channel {ch}"
        );
    }
    let said = format!(
        "alpha {:.3} deg, the\nelevator at {:+.4}",
        worked.alpha_rad.to_degrees(),
        worked.channels[7]
    );
    assert!(DOC.contains(&said), "the reference states the trim: {said}");
    assert!(DOC.contains(&format!("the throttle at {:.4}", worked.channels[4])));
}

/// The README points a reader at the reference.
#[test]
fn the_readme_links_the_reference() {
    assert!(README.contains("(docs/airframe.md)"));
}
