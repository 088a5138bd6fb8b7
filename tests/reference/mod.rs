//! Reading the file-format references the doc tests hold to their parsers
//! (docs/scenario.md by tests/scenario_docs.rs, docs/airframe.md by tests/airframe_docs.rs):
//! their ```toml examples, the rows of their key tables, and the names a serde message
//! lists, so that both tests read the documents and the parsers' messages alike.

#![allow(dead_code)]

use std::collections::BTreeSet;
use toml::{Table, Value};

/// One documented key: a row `| `key` | type | unit | default | allowed | meaning |`.
pub struct Row {
    pub key: String,
    pub default: String,
    pub allowed: String,
}

/// The row of a key table that `line` is, if it starts like one (`| `key` |`); a line that
/// starts so with other than six cells is a malformed row.
pub fn row(line: &str) -> Option<Row> {
    if !line.starts_with("| `") {
        return None;
    }
    let cells: Vec<&str> = line.split('|').map(str::trim).collect();
    assert_eq!(cells.len(), 8, "a row of six cells: {line}");
    Some(Row {
        key: cells[1].trim_matches('`').to_string(),
        default: cells[4].to_string(),
        allowed: cells[5].to_string(),
    })
}

/// The ```toml blocks of a Markdown text.
pub fn toml_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<Vec<&str>> = None;
    for line in text.lines() {
        match (&mut current, line.trim()) {
            (None, "```toml") => current = Some(Vec::new()),
            (Some(b), "```") => {
                blocks.push(b.join("\n"));
                current = None;
            }
            (Some(b), _) => b.push(line),
            _ => {}
        }
    }
    blocks
}

/// The backticked names after "expected" in a serde message (`expected one of `a`, `b``,
/// `expected `a` or `b``), ignoring a "(did you mean ...)" hint.
pub fn expected_names(message: &str) -> BTreeSet<String> {
    let after = message
        .split_once("expected")
        .unwrap_or_else(|| panic!("no list in: {message}"))
        .1;
    let after = after.split(" (did you mean").next().unwrap_or(after);
    after
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The quoted strings written in backticks in a cell: `"rk4"`, `"ab2"` -> {rk4, ab2}.
pub fn quoted_choices(cell: &str) -> BTreeSet<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| t.len() >= 2 && t.starts_with('"') && t.ends_with('"'))
        .map(|t| t.trim_matches('"').to_string())
        .collect()
}

/// A default cell written as one TOML value in backticks (`` `0.004` ``, `` `"rk4"` ``),
/// as that value; None for `required`, `none` or a default described in words. `what`
/// names the row in the message of a cell that looks like a value and is none.
pub fn literal_default(cell: &str, what: &str) -> Option<Value> {
    let literal = cell.len() > 2
        && cell.starts_with('`')
        && cell.ends_with('`')
        && cell.matches('`').count() == 2;
    if !literal {
        return None;
    }
    let parsed: Table = toml::from_str(&format!("v = {}", cell.trim_matches('`')))
        .unwrap_or_else(|e| panic!("{what} default {cell}: {e}"));
    Some(parsed["v"].clone())
}

/// The value a choices probe writes into a string-valued key.
pub const NOT_A_CHOICE: &str = "zz_not_a_choice";

/// The choices the parser offers for a key set to [`NOT_A_CHOICE`], from its error `err`:
/// the variants an "unknown variant" error lists (and true: the key is an enum); for a key
/// that names an airframe (`names_airframe`), the built-in airframes its "unknown
/// airframe" error means; else none.
pub fn parser_choices(err: &str, names_airframe: bool) -> (BTreeSet<String>, bool) {
    if err.contains(&format!("unknown variant `{NOT_A_CHOICE}`")) {
        (expected_names(err), true)
    } else if names_airframe {
        assert!(err.contains("unknown airframe"), "{err}");
        let names = sixdof::airframe::builtin_names().into_iter();
        (names.map(str::to_string).collect(), false)
    } else {
        (BTreeSet::new(), false)
    }
}
