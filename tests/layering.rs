//! The crate's layers, checked from its sources: every file under `src/` opens with a module
//! doc that says what it may use ("May use: ..."), naming each crate module its code refers
//! to, and no module reaches up a layer. Physics (every module but `sim` and the three on
//! top) never uses `sim` or those; the simulation (`sim`) never uses the top: `link`,
//! `batch` and `view` (the viewer), side by side, none using another.
//!
//! References are read from the code with comments, strings and character literals taken
//! out: `crate::a::b`, `crate::{a, b::c}` (one `use` over several lines too), and a chain of
//! `super::` that climbs to the crate root. `main.rs` names the library as `sixdof::`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The physics modules: the top-level modules that are neither the simulation nor the links.
const PHYSICS: &[&str] = &[
    "actuators",
    "aero",
    "airframe",
    "atmosphere",
    "channels",
    "config",
    "dynamics",
    "earth",
    "expr",
    "frames",
    "ground",
    "launcher",
    "mass",
    "output_map",
    "propulsion",
    "sensors",
    "units",
    "variation",
];
/// The simulation layer, above physics.
const SIM: &str = "sim";
/// The links, the top layer.
const LINK: &str = "link";
/// Campaigns of headless runs: on top beside the links, above the simulation.
const BATCH: &str = "batch";
/// The viewer, a front end fed by the simulation's probe: on top beside the others.
const VIEW: &str = "view";
/// Model importers (front ends that read published models and write airframe files): on
/// top beside the links.
const IMPORT: &str = "import";
/// The modules on top of the simulation.
const TOP: &[&str] = &[LINK, BATCH, VIEW, IMPORT];

/// The sentence every opening module doc carries.
const MAY_USE: &str = "May use:";

struct Source {
    /// Path under `src/`, with `/` separators.
    rel: String,
    text: String,
}

impl Source {
    /// The top-level module the file belongs to (`lib` and `main` for the two roots).
    fn top(&self) -> &str {
        let first = self.rel.split('/').next().unwrap_or_default();
        first.strip_suffix(".rs").unwrap_or(first)
    }

    /// How deep the file's module is below the crate root: `frames.rs` and `ground/mod.rs`
    /// are 1, `ground/contact.rs` is 2.
    fn depth(&self) -> usize {
        let parts: Vec<&str> = self.rel.split('/').collect();
        match parts.last() {
            Some(&"mod.rs") => parts.len() - 1,
            _ => parts.len(),
        }
    }
}

fn src_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `.rs` file under `src/`, sorted by path.
fn sources() -> Vec<Source> {
    let root = src_dir();
    let mut paths = Vec::new();
    collect(&root, &mut paths);
    paths.sort();
    let sources: Vec<Source> = paths
        .iter()
        .map(|p| Source {
            rel: p
                .strip_prefix(&root)
                .expect("under src/")
                .to_string_lossy()
                .replace('\\', "/"),
            text: std::fs::read_to_string(p).expect("a readable source file"),
        })
        .collect();
    assert!(
        sources.iter().any(|s| s.rel == "lib.rs"),
        "src/lib.rs not found"
    );
    sources
}

/// The opening `//!` lines, without the marker and its one space.
fn opening_doc(text: &str) -> Vec<&str> {
    text.lines()
        .take_while(|l| l.starts_with("//!"))
        .map(|l| {
            let l = &l[3..];
            l.strip_prefix(' ').unwrap_or(l)
        })
        .collect()
}

/// The "May use:" sentence of an opening doc and the rest of its paragraph, on one line.
fn may_use(text: &str) -> Option<String> {
    let doc = opening_doc(text);
    let start = doc.iter().position(|l| l.contains(MAY_USE))?;
    let first = &doc[start][doc[start].find(MAY_USE)?..];
    let rest = doc[start + 1..].iter().take_while(|l| !l.trim().is_empty());
    Some(
        std::iter::once(first)
            .chain(rest.copied())
            .collect::<Vec<_>>()
            .join(" "),
    )
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The code of a file with comments (doc comments too), string literals and character
/// literals blanked, so that only real paths remain.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let prev_ident = i > 0 && is_ident(c[i - 1]);
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r'
            && (!prev_ident || (i >= 1 && c[i - 1] == 'b' && !(i >= 2 && is_ident(c[i - 2]))))
            && matches!(c.get(i + 1), Some('"') | Some('#'))
        {
            // A raw string r"..." or r#"..."#: it ends at a quote followed by as many hashes.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            while j < c.len() {
                if c[j] == '"' && (0..hashes).all(|k| c.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            // A character literal ('x', '\n', '\u{..}') or a lifetime ('a, 'static).
            if c.get(i + 1) == Some(&'\\') {
                let mut j = i + 3; // past the backslash and the escaped character
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                out.push_str("' '");
                i = j + 1;
            } else if c.get(i + 2) == Some(&'\'') {
                out.push_str("' '");
                i += 3;
            } else {
                out.push('\'');
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The names a `{ ... }` group of a path brings in at its top level: `{a, b::c, d as e}`
/// gives `a`, `b`, `d`. `from` is at the `{`.
fn group_heads(c: &[char], from: usize) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut expect_head = true;
    let mut i = from;
    while i < c.len() {
        match c[i] {
            '{' => {
                depth += 1;
                if depth == 1 {
                    expect_head = true;
                }
            }
            '}' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            ',' if depth == 1 => expect_head = true,
            ch if depth == 1 && expect_head && is_ident(ch) => {
                let start = i;
                while i < c.len() && is_ident(c[i]) {
                    i += 1;
                }
                heads.push(c[start..i].iter().collect());
                expect_head = false;
                continue;
            }
            ch if depth == 1 && !ch.is_whitespace() => expect_head = false,
            _ => {}
        }
        i += 1;
    }
    heads
}

/// What follows `root::` wherever it starts a path: the identifier, or the heads of a
/// `{ ... }` group.
fn heads_after(code: &str, root: &str) -> BTreeSet<String> {
    let c: Vec<char> = code.chars().collect();
    let pattern: Vec<char> = format!("{root}::").chars().collect();
    let mut found = BTreeSet::new();
    let mut i = 0;
    while i + pattern.len() <= c.len() {
        let starts_path = i == 0 || !is_ident(c[i - 1]);
        if starts_path && c[i..i + pattern.len()] == pattern[..] {
            let mut j = i + pattern.len();
            while j < c.len() && c[j].is_whitespace() {
                j += 1;
            }
            if c.get(j) == Some(&'{') {
                found.extend(group_heads(&c, j));
            } else {
                let start = j;
                while j < c.len() && is_ident(c[j]) {
                    j += 1;
                }
                if j > start {
                    found.insert(c[start..j].iter().collect());
                }
            }
            i += pattern.len();
        } else {
            i += 1;
        }
    }
    found
}

/// The top-level crate modules a file's code refers to through `crate::` (or `sixdof::` in
/// the binary). With `climb`, also those that a chain of `super::` reaches from the root.
fn modules_used(source: &Source, climb: bool) -> BTreeSet<String> {
    let code = code_only(&source.text);
    let root = if source.rel == "main.rs" {
        "sixdof"
    } else {
        "crate"
    };
    let mut used = heads_after(&code, root);
    if climb {
        let up_to_root = "super::".repeat(source.depth());
        used.extend(heads_after(&code, up_to_root.trim_end_matches("::")));
    }
    let top_level = top_level_modules();
    used.retain(|m| top_level.contains(m) && m != source.top());
    used
}

/// The modules `src/lib.rs` declares.
fn top_level_modules() -> BTreeSet<String> {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).expect("src/lib.rs");
    lib.lines()
        .filter_map(|l| {
            let l = l.trim();
            let l = l.strip_prefix("pub ").unwrap_or(l);
            l.strip_prefix("mod ")?.strip_suffix(';').map(str::to_owned)
        })
        .collect()
}

/// Whether `sentence` names `path` (`crate::frames`), not merely a longer name beginning so.
fn names(sentence: &str, path: &str) -> bool {
    sentence.match_indices(path).any(|(at, _)| {
        let after = sentence[at + path.len()..].chars().next();
        !after.is_some_and(is_ident)
    })
}

fn fail_with(failures: Vec<String>, what: &str) {
    assert!(failures.is_empty(), "{what}:\n  {}", failures.join("\n  "));
}

#[test]
fn every_module_belongs_to_a_layer() {
    let mut failures = Vec::new();
    for m in top_level_modules() {
        if !PHYSICS.contains(&m.as_str()) && m != SIM && !TOP.contains(&m.as_str()) {
            failures.push(format!("src/lib.rs declares `{m}`, which is in no layer"));
        }
    }
    for s in sources() {
        let top = s.top();
        if !PHYSICS.contains(&top) && ![SIM, "lib", "main"].contains(&top) && !TOP.contains(&top) {
            failures.push(format!("src/{} belongs to no layer", s.rel));
        }
    }
    fail_with(failures, "modules outside the layers of tests/layering.rs");
}

#[test]
fn every_module_doc_says_what_it_may_use() {
    let mut failures = Vec::new();
    for s in sources() {
        if !s.text.starts_with("//!") {
            failures.push(format!(
                "src/{}: does not open with a `//!` module doc",
                s.rel
            ));
            continue;
        }
        match may_use(&s.text) {
            None => failures.push(format!(
                "src/{}: its module doc has no \"{MAY_USE}\"",
                s.rel
            )),
            Some(sentence) if sentence[MAY_USE.len()..].trim().is_empty() => {
                failures.push(format!("src/{}: \"{MAY_USE}\" names nothing", s.rel))
            }
            Some(_) => {}
        }
    }
    fail_with(failures, "module docs that do not say what they may use");
}

#[test]
fn every_module_doc_names_the_crate_modules_it_uses() {
    let mut failures = Vec::new();
    for s in sources() {
        let Some(sentence) = may_use(&s.text) else {
            continue; // reported by every_module_doc_says_what_it_may_use
        };
        let root = if s.rel == "main.rs" {
            "sixdof"
        } else {
            "crate"
        };
        for m in modules_used(&s, false) {
            if !names(&sentence, &format!("{root}::{m}")) {
                failures.push(format!(
                    "src/{}: uses `{root}::{m}` but its \"{MAY_USE}\" does not name it",
                    s.rel
                ));
            }
        }
    }
    fail_with(failures, "module docs that leave out a module they use");
}

#[test]
fn no_physics_module_reaches_up_to_sim_or_link() {
    let mut failures = Vec::new();
    for s in sources().iter().filter(|s| PHYSICS.contains(&s.top())) {
        for m in modules_used(s, true) {
            if m == SIM || TOP.contains(&m.as_str()) {
                failures.push(format!("src/{}: physics uses `crate::{m}`", s.rel));
            }
        }
    }
    fail_with(failures, "physics modules that use the layers above them");
}

#[test]
fn no_simulation_module_reaches_up_to_link_batch_or_view() {
    let mut failures = Vec::new();
    for s in sources().iter().filter(|s| s.top() == SIM) {
        for &top in TOP {
            if modules_used(s, true).contains(top) {
                failures.push(format!("src/{}: the simulation uses `crate::{top}`", s.rel));
            }
        }
    }
    fail_with(
        failures,
        "simulation modules that use the layers above them",
    );
}

#[test]
fn the_modules_on_top_stay_apart() {
    let mut failures = Vec::new();
    for s in sources() {
        let used = modules_used(&s, true);
        for &top in TOP.iter().filter(|&&t| t == s.top()) {
            for other in TOP.iter().filter(|&&o| o != top && used.contains(o)) {
                failures.push(format!("src/{}: `{top}` uses `crate::{other}`", s.rel));
            }
        }
    }
    fail_with(
        failures,
        "links, campaigns and the viewer that reach into each other",
    );
}

/// The reader above must see the forms it is there for, or the layer tests prove nothing.
#[test]
fn the_reference_reader_sees_every_form_of_path() {
    let reaches_up = |rel: &str, text: &str| {
        let source = Source {
            rel: rel.to_owned(),
            text: text.to_owned(),
        };
        let used = modules_used(&source, true);
        used.contains(SIM) || used.contains(LINK) || used.contains(VIEW)
    };
    assert!(reaches_up("ground/x.rs", "use crate::sim::World;\n"));
    assert!(reaches_up(
        "ground/x.rs",
        "use crate::{\n    frames::Vec3,\n    sim,\n};\n"
    ));
    assert!(reaches_up(
        "ground/x.rs",
        "use crate::{frames::{Vec3, dcm}, link::host};\n"
    ));
    assert!(reaches_up("ground/x.rs", "fn f() { crate::sim::fly(); }\n"));
    assert!(reaches_up("ground/x.rs", "use super::super::sim::World;\n"));
    assert!(reaches_up("ground/mod.rs", "use super::link;\n"));
    assert!(reaches_up(
        "ground/x.rs",
        "const Q: char = '\\'';\nuse crate::sim;\n"
    ));
    assert!(reaches_up(
        "ground/x.rs",
        "fn f<'a>(_: &'a str) {}\nuse crate::link;\n"
    ));
    assert!(!reaches_up(
        "ground/x.rs",
        "// crate::sim\n/* crate::link */\n"
    ));
    assert!(!reaches_up(
        "ground/x.rs",
        "const S: &str = \"\\\"crate::sim\";\n"
    ));
    assert!(!reaches_up(
        "ground/x.rs",
        "const S: &str = r#\"crate::link\"#;\n"
    ));
    assert!(!reaches_up(
        "ground/x.rs",
        "use super::simple;\nuse crate::simulated;\n"
    ));
    assert!(!reaches_up("ground/x.rs", "use super::sim;\n"));
    assert!(reaches_up("ground/x.rs", "use crate::view::geometry;\n"));

    assert!(names("May use: [`crate::frames`].", "crate::frames"));
    assert!(!names("May use: [`crate::frames_x`].", "crate::frames"));
    let doc = "//! Owns x.\n//!\n//! May use: [`crate::a`],\n//! [`crate::b`].\n//!\n//! More.\n";
    assert_eq!(
        may_use(doc).as_deref(),
        Some("May use: [`crate::a`], [`crate::b`].")
    );
    assert_eq!(may_use("//! Owns x.\n\n//! May use: nothing.\n"), None);
}
