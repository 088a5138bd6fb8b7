//! docs/scenario.md, the scenario file reference, against the parser it documents
//! (`Scenario::from_toml`: the serde structs of src/sim/scenario.rs, src/sim/schedule.rs,
//! src/earth/mod.rs and src/atmosphere/, all `deny_unknown_fields`). The parser is the
//! reference: its "unknown field `x`, expected one of ..." and "unknown variant" messages
//! list what each table accepts, so nothing here repeats the list of keys, and a key added
//! to a struct without a line in the reference fails a test, as does a documented key the
//! parser rejects.

mod reference;

use reference::{
    NOT_A_CHOICE, Row, expected_names, literal_default, parser_choices, quoted_choices, toml_blocks,
};
use sixdof::sim::Scenario;
use std::collections::BTreeSet;
use std::path::Path;
use toml::{Table, Value};

const DOC: &str = include_str!("../docs/scenario.md");
const README: &str = include_str!("../README.md");

/// One documented table: its key path ("" for the top level, `environment.wind.shear`,
/// `controls` for the `[[controls]]` array) and its rows.
struct Section {
    path: String,
    rows: Vec<Row>,
}

/// The sections of docs/scenario.md: each `## ` heading, `Top level` or `` `[path]` `` /
/// `` `[[path]]` ``, with the table rows under it.
fn sections() -> Vec<Section> {
    let mut out: Vec<Section> = Vec::new();
    for line in DOC.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            let path = if h == "Top level" {
                String::new()
            } else {
                h.trim_matches(|c| c == '`' || c == '[' || c == ']')
                    .to_string()
            };
            out.push(Section {
                path,
                rows: Vec::new(),
            });
        } else if let Some(row) = reference::row(line) {
            let section = out.last_mut().expect("rows under a heading");
            section.rows.push(row);
        }
    }
    out
}

/// The README's scenario examples: the toml blocks of its "Scenario files" section.
fn readme_scenarios() -> Vec<String> {
    let start = README
        .find("## Scenario files")
        .expect("README has a Scenario files section");
    let rest = &README[start + 3..];
    let end = rest.find("\n## ").unwrap_or(rest.len());
    toml_blocks(&rest[..end])
}

fn parse(text: &str) -> Result<Scenario, String> {
    Scenario::from_toml(
        "docs/scenario.md",
        text,
        Path::new(env!("CARGO_MANIFEST_DIR")),
    )
    .map_err(|e| e.to_string())
}

/// The doc's examples as TOML tables.
fn examples() -> Vec<Table> {
    toml_blocks(DOC)
        .iter()
        .map(|b| toml::from_str(b).unwrap_or_else(|e| panic!("{e}\n{b}")))
        .collect()
}

/// Every table at `path` in `t` (one per element of an array of tables).
fn tables_at<'a>(t: &'a mut Table, path: &str, out: &mut Vec<&'a mut Table>) {
    if path.is_empty() {
        out.push(t);
        return;
    }
    let (head, rest) = path.split_once('.').unwrap_or((path, ""));
    match t.get_mut(head) {
        Some(Value::Table(sub)) => tables_at(sub, rest, out),
        Some(Value::Array(items)) => {
            for v in items {
                if let Value::Table(sub) = v {
                    tables_at(sub, rest, out);
                }
            }
        }
        _ => {}
    }
}

/// Each place the examples write the table `path`: (example, its k-th such table).
fn places(path: &str) -> Vec<(Table, usize)> {
    let mut out = Vec::new();
    for mut e in examples() {
        let mut found = Vec::new();
        tables_at(&mut e, path, &mut found);
        let n = found.len();
        out.extend((0..n).map(|k| (e.clone(), k)));
    }
    out
}

/// The example `e` with its `k`-th table at `path` edited by `f`, as TOML text.
fn edited(e: &Table, path: &str, k: usize, f: impl FnOnce(&mut Table)) -> String {
    let mut e = e.clone();
    let mut found = Vec::new();
    tables_at(&mut e, path, &mut found);
    f(found.swap_remove(k));
    toml::to_string(&e).expect("serialise")
}

/// The first place an example writes `key` in the table `path`.
fn place_of(path: &str, key: &str) -> Option<(Table, usize)> {
    places(path).into_iter().find(|(e, k)| {
        let mut e = e.clone();
        let mut found = Vec::new();
        tables_at(&mut e, path, &mut found);
        found[*k].contains_key(key)
    })
}

/// What a scenario means, for comparing two spellings of one: the configuration and the
/// control schedule built from it (a written `before = 0.0` and an absent one differ as
/// `Option`s in the configuration but build the same step).
fn meaning(s: &Scenario) -> (sixdof::sim::scenario::ScenarioConfig, String) {
    let mut c = s.config.clone();
    c.controls.clear();
    (c, format!("{:?}", s.schedule))
}

/// Every example in the reference, and the README's scenario examples, load as scenarios
/// (airframe built, values validated), as written.
#[test]
fn every_toml_example_in_the_reference_and_the_readme_loads() {
    let doc = toml_blocks(DOC);
    assert!(
        doc.len() >= 15,
        "the reference has its examples ({})",
        doc.len()
    );
    let readme = readme_scenarios();
    assert!(!readme.is_empty(), "the README shows a scenario");
    for block in doc.iter().chain(readme.iter()) {
        if let Err(e) = parse(block) {
            panic!("{e}\n--- in ---\n{block}");
        }
    }
}

/// Each documented table lists exactly the keys the parser accepts there: the names its
/// unknown-key error lists, plus those the examples write (the earth `model` tag, which
/// serde does not list). And each key the parser accepts as a table has its own section,
/// so a new sub-table cannot go undocumented.
#[test]
fn each_table_documents_exactly_the_keys_the_parser_accepts() {
    let sections = sections();
    let documented_paths: BTreeSet<&str> = sections.iter().map(|s| s.path.as_str()).collect();
    for s in &sections {
        let places = places(&s.path);
        assert!(!places.is_empty(), "no example writes [{}]", s.path);
        let mut accepted = BTreeSet::new();
        for (e, k) in &places {
            let text = edited(e, &s.path, *k, |t| {
                accepted.extend(t.keys().cloned());
                t.insert("zz_not_a_key".into(), Value::Integer(0));
            });
            let err = parse(&text).expect_err("an unknown key is an error");
            assert!(err.contains("unknown field `zz_not_a_key`"), "{err}");
            accepted.extend(expected_names(&err));
        }
        let documented: BTreeSet<String> = s.rows.iter().map(|r| r.key.clone()).collect();
        assert_eq!(
            documented, accepted,
            "[{}]: documented keys (left) vs the parser's (right)",
            s.path
        );
        for key in &accepted {
            let child = if s.path.is_empty() {
                key.clone()
            } else {
                format!("{}.{key}", s.path)
            };
            let is_table = places.iter().any(|(e, k)| {
                let mut e = e.clone();
                let mut found = Vec::new();
                tables_at(&mut e, &s.path, &mut found);
                match found[*k].get(key) {
                    Some(Value::Table(_)) => true,
                    Some(Value::Array(a)) => a.iter().any(Value::is_table),
                    _ => false,
                }
            });
            // the simulation parameters have their own reference, docs/params.md,
            // checked against the registry by tests/params.rs
            let own_reference = ["params", "param_changes"].contains(&child.as_str());
            if is_table && !own_reference {
                assert!(
                    documented_paths.contains(child.as_str()),
                    "[{child}] has no section"
                );
            }
        }
    }
}

/// Every documented key is written in at least one example, which loads (the previous
/// test), so each key has a working example.
#[test]
fn every_documented_key_has_an_example() {
    for s in sections() {
        for r in &s.rows {
            assert!(
                place_of(&s.path, &r.key).is_some(),
                "no example writes {}.{}",
                s.path,
                r.key
            );
        }
    }
}

/// A key that takes one of a set of strings documents exactly the parser's set (the
/// "unknown variant" error of a value it cannot take lists them); the airframe's choices
/// are the built-in airframes. Keys without a set of strings document none.
#[test]
fn documented_choices_are_the_parsers() {
    let mut enums = 0;
    for s in sections() {
        for r in &s.rows {
            let (e, k) = place_of(&s.path, &r.key).expect("an example (previous test)");
            let text = edited(&e, &s.path, k, |t| {
                t.insert(r.key.clone(), Value::String(NOT_A_CHOICE.into()));
            });
            let err = parse(&text).err().unwrap_or_default();
            let documented = quoted_choices(&r.allowed);
            let (parsers, is_enum) = parser_choices(&err, s.path.is_empty() && r.key == "airframe");
            enums += usize::from(is_enum);
            assert_eq!(documented, parsers, "{}.{}: {err}", s.path, r.key);
        }
    }
    // integrator, rates_relative_to, model, gravity, severity, axes, kind
    assert_eq!(enums, 7, "the string-valued keys were all probed");
}

/// A default written as a TOML value in the reference is the parser's: the example that
/// writes the key means the same with the key set to that value as with it left out.
#[test]
fn documented_defaults_are_the_parsers() {
    let mut checked = 0;
    for s in sections() {
        for r in &s.rows {
            let d = r.default.as_str();
            let Some(value) = literal_default(d, &format!("{}.{}", s.path, r.key)) else {
                continue; // required, none, or described in words
            };
            let (e, k) = place_of(&s.path, &r.key).expect("an example (previous test)");
            let set = edited(&e, &s.path, k, |t| {
                t.insert(r.key.clone(), value.clone());
            });
            let unset = edited(&e, &s.path, k, |t| {
                t.remove(&r.key);
            });
            let (set, unset) = (parse(&set).unwrap(), parse(&unset).unwrap());
            assert!(
                meaning(&set) == meaning(&unset),
                "{}.{}: the documented default {d} is not the parser's",
                s.path,
                r.key
            );
            checked += 1;
        }
    }
    assert!(checked >= 15, "defaults checked: {checked}");
}

/// The README points a reader at the reference.
#[test]
fn the_readme_links_the_reference() {
    assert!(README.contains("(docs/scenario.md)"));
}
