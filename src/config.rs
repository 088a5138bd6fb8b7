//! TOML files (airframes, scenarios) with errors that name file, line, column and key.
//!
//! May use: nothing else in the crate.
//!
//! Every error that loading a configuration file can produce is a [`ConfigError`], printed as
//!
//! ```text
//! FILE:LINE:COLUMN: KEY: MESSAGE
//! airframes/quadx.toml:5:1: mass.mas_kg: unknown field `mas_kg`, expected one of `mass_kg`, ... (did you mean `mass_kg`?)
//! ```
//!
//! the `file:line:column:` prefix of compiler diagnostics, so editors can jump to it. LINE and
//! COLUMN are 1-based; COLUMN counts Unicode characters (not bytes) from the start of the line.
//! KEY is the dotted TOML path of the key concerned (`mass.mass_kg`, `rotors[2].arm_m` for
//! the third element of an array or array of tables); it is empty when no key applies and is
//! then printed as `-`. A file that cannot be read has line 0 and column 0 (no place in the
//! file is meant) and prints as `FILE: MESSAGE`. The binary exits with [`EXIT_CODE`] on any
//! of these errors, except an unreadable file: an I/O failure, exit 1.
//!
//! Three stages produce errors:
//! 1. syntax (malformed TOML): the parser's position; the key is the nearest one written on or
//!    above the offending line, found by a line scan (a heuristic, since no tree exists);
//! 2. schema (serde: unknown key, missing key, wrong type, wrong array length): the position
//!    serde/`toml` reports, and the innermost key whose key or value span (from a
//!    span-keeping [`toml_edit::Document`]) contains it; a missing key is reported at the
//!    header of its table (line 1 for the top level);
//! 3. semantics ([`ValidationError`] from a `build`/`validate` step, which knows only the key
//!    path): [`locate`] finds that key's value in the document (or its nearest existing
//!    parent, or line 1).
//!
//! Nothing here panics on any input text (tested with mutated files in `tests/bad_input.rs`).

use serde::de::DeserializeOwned;
use std::fmt;
use std::ops::Range;
use std::path::Path;

/// Process exit code for any configuration error (bad file, bad key, bad value).
pub const EXIT_CODE: i32 = 2;

/// A semantic error found after parsing, located by its dotted key path (`mass.mass_kg`).
#[derive(Clone, Debug, PartialEq)]
pub struct ValidationError {
    pub key_path: String,
    pub message: String,
}

impl ValidationError {
    pub fn new(key_path: impl Into<String>, message: impl Into<String>) -> Self {
        ValidationError {
            key_path: key_path.into(),
            message: message.into(),
        }
    }
}

/// Any error loading a configuration file. `Display` is `FILE:LINE:COLUMN: KEY: MESSAGE`
/// (an empty key is printed as `-`); see the module documentation for the meaning of each.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    pub file: String,
    /// 1-based line; 0 when the file could not be read.
    pub line: usize,
    /// 1-based column in characters; 0 when the file could not be read.
    pub column: usize,
    /// Dotted key path (`mass.ixz_kgm2`, `w[1].x`), empty if none applies.
    pub key: String,
    /// One line, saying what was expected.
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            // no place in the file is meant (an unreadable file, a command-line option)
            return match self.key.as_str() {
                "" => write!(f, "{}: {}", self.file, self.message),
                key => write!(f, "{}: {}: {}", self.file, key, self.message),
            };
        }
        let key = if self.key.is_empty() { "-" } else { &self.key };
        write!(
            f,
            "{}:{}:{}: {}: {}",
            self.file, self.line, self.column, key, self.message
        )
    }
}

impl std::error::Error for ConfigError {}

impl ConfigError {
    /// The file could not be read at all (missing, unreadable): an I/O failure rather than
    /// bad content, printed as `FILE: cannot read file: ...`.
    pub fn is_unreadable(&self) -> bool {
        self.line == 0 && self.column == 0 && self.key.is_empty()
    }

    /// An error at byte `offset` of `text` (clamped into the text, so any offset is safe).
    fn at(file: &str, text: &str, offset: usize, key: String, message: String) -> ConfigError {
        let (line, column) = line_column(text, offset);
        ConfigError {
            file: file.to_string(),
            line,
            column,
            key,
            message,
        }
    }
}

/// Parse `text` (named `file` in messages) into `T`.
pub fn from_str<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| describe(file, text, &e))
}

/// Turn a validation error into a located one: the position of the value at `err.key_path`
/// (for a table, its header), else of its nearest existing parent, else line 1, column 1.
/// The key reported is always `err.key_path` as given.
pub fn locate(file: &str, text: &str, err: &ValidationError) -> ConfigError {
    let offset = toml_edit::Document::parse(text)
        .ok()
        .and_then(|doc| {
            let entries = entries_of(&doc);
            path_prefixes(&err.key_path)
                .iter()
                .rev()
                .find_map(|prefix| {
                    entries
                        .iter()
                        .find(|e| &e.path == prefix)
                        .and_then(|e| e.value_span.clone().or(e.key_span.clone()))
                        .map(|span| span.start)
                })
        })
        .unwrap_or(0);
    ConfigError::at(
        file,
        text,
        offset,
        err.key_path.clone(),
        one_line(&err.message),
    )
}

/// Whether the document `text` writes the key `key_path`: None if not (or if it is not
/// TOML), Some(true) for a table there (a `[table]`, implicit or not, or an inline table),
/// Some(false) for any other value. For layered documents (an airframe variant over its
/// base), which find the file that writes a key.
pub fn written_as_table(text: &str, key_path: &str) -> Option<bool> {
    let doc = toml_edit::Document::parse(text).ok()?;
    let canonical = path_prefixes(key_path).pop()?;
    entries_of(&doc)
        .iter()
        .find(|e| e.path == canonical)
        .map(|e| e.table)
}

/// The canonical forms of every prefix of a key path, shortest first: `a.b[2].c` -> `a`,
/// `a.b`, `a.b[2]`, `a.b[2].c`.
pub fn key_prefixes(key_path: &str) -> Vec<String> {
    path_prefixes(key_path)
}

/// `err`, located in the document `from` (which it was found in), moved to the same key in
/// `file`'s `text`: at the key itself where `err` points at the key in `from` (an unknown
/// key), else as [`locate`] puts it (at the value).
pub fn relocate(err: &ConfigError, from: &str, file: &str, text: &str) -> ConfigError {
    let key_start = |t: &str| {
        let doc = toml_edit::Document::parse(t).ok()?;
        let canonical = path_prefixes(&err.key).pop()?;
        entries_of(&doc)
            .into_iter()
            .find(|e| e.path == canonical)
            .and_then(|e| e.key_span)
            .map(|s| s.start)
    };
    let at_key = key_start(from).is_some_and(|o| line_column(from, o) == (err.line, err.column));
    match key_start(text).filter(|_| at_key) {
        Some(offset) => ConfigError::at(file, text, offset, err.key.clone(), err.message.clone()),
        None => locate(file, text, &ValidationError::new(&err.key, &err.message)),
    }
}

/// Read a file; a missing or unreadable file is a ConfigError too, at line 0, column 0 with
/// an empty key ([`ConfigError::is_unreadable`]), printed without the position:
/// `PATH: cannot read file: No such file or directory (os error 2)`.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.display().to_string(),
        line: 0,
        column: 0,
        key: String::new(),
        message: format!("cannot read file: {e}"),
    })
}

/// 1-based (line, column in characters) of byte `offset`, clamped into `text` and moved back
/// to a character boundary.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// The located error of a `toml`/serde failure.
fn describe(file: &str, text: &str, err: &toml::de::Error) -> ConfigError {
    let raw = one_line(err.message());
    let span = err.span();
    let doc = toml_edit::Document::parse(text).ok();
    let entries = doc.as_ref().map(entries_of).unwrap_or_default();

    if let Some(field) = missing_field(&raw) {
        // serde reports a missing key at the table that lacks it: a header, an inline
        // table, or 0..0 for the top level.
        let table = span
            .as_ref()
            .and_then(|s| {
                entries
                    .iter()
                    .find(|e| e.value_span.as_ref() == Some(s))
                    .map(|e| e.path.clone())
            })
            .unwrap_or_default();
        let offset = if table.is_empty() {
            0
        } else {
            span.map_or(0, |s| s.start)
        };
        let message = if table.is_empty() {
            format!("missing required key `{field}` at the top level")
        } else {
            format!("missing required key `{field}` in table `{table}`")
        };
        return ConfigError::at(file, text, offset, join_key(&table, &field), message);
    }

    let offset = span.map_or(0, |s| s.start);
    let key = innermost(&entries, offset).unwrap_or_else(|| nearest_key(text, offset));
    ConfigError::at(file, text, offset, key, explain(&raw))
}

/// One key (or array element) of the document with where its key and value are written.
struct Entry {
    path: String,
    key_span: Option<Range<usize>>,
    /// For a `[table]` the header, for an inline table or array the whole `{...}`/`[...]`.
    value_span: Option<Range<usize>>,
    /// Whether the value is a table (a `[table]`, implicit or not, or an inline table).
    table: bool,
}

/// Every key and array element of `doc`, depth first, with canonical paths.
fn entries_of<S>(doc: &toml_edit::Document<S>) -> Vec<Entry> {
    let mut out = Vec::new();
    walk_table(doc.as_table(), "", &mut out);
    out
}

fn walk_table(table: &toml_edit::Table, path: &str, out: &mut Vec<Entry>) {
    for (name, item) in table.iter() {
        let child = join_key(path, name);
        out.push(Entry {
            path: child.clone(),
            key_span: table.key(name).and_then(|k| k.span()),
            value_span: item.span(),
            table: item.is_table_like(),
        });
        walk_item(item, &child, out);
    }
}

fn walk_item(item: &toml_edit::Item, path: &str, out: &mut Vec<Entry>) {
    match item {
        toml_edit::Item::Table(t) => walk_table(t, path, out),
        toml_edit::Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                let child = format!("{path}[{i}]");
                out.push(Entry {
                    path: child.clone(),
                    key_span: None,
                    value_span: t.span(),
                    table: true,
                });
                walk_table(t, &child, out);
            }
        }
        toml_edit::Item::Value(v) => walk_value(v, path, out),
        toml_edit::Item::None => {}
    }
}

fn walk_value(value: &toml_edit::Value, path: &str, out: &mut Vec<Entry>) {
    match value {
        toml_edit::Value::InlineTable(t) => {
            for (name, v) in t.iter() {
                let child = join_key(path, name);
                out.push(Entry {
                    path: child.clone(),
                    key_span: t.key(name).and_then(|k| k.span()),
                    value_span: v.span(),
                    table: v.is_inline_table(),
                });
                walk_value(v, &child, out);
            }
        }
        toml_edit::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                let child = format!("{path}[{i}]");
                out.push(Entry {
                    path: child.clone(),
                    key_span: None,
                    value_span: v.span(),
                    table: v.is_inline_table(),
                });
                walk_value(v, &child, out);
            }
        }
        _ => {}
    }
}

/// The path of the innermost entry whose key or value span contains `offset` (the smallest
/// containing span wins; an empty span contains its own start).
fn innermost(entries: &[Entry], offset: usize) -> Option<String> {
    let contains = |s: &Option<Range<usize>>| {
        s.as_ref()
            .filter(|s| s.contains(&offset) || (s.is_empty() && s.start == offset))
            .map(|s| s.len())
    };
    entries
        .iter()
        .filter_map(|e| {
            let len = match (contains(&e.key_span), contains(&e.value_span)) {
                (Some(a), Some(b)) => a.min(b),
                (a, b) => a.or(b)?,
            };
            Some((len, e))
        })
        .min_by_key(|(len, e)| (*len, usize::MAX - e.path.len()))
        .map(|(_, e)| e.path.clone())
}

/// `path.key`, quoting `key` if it is not a bare TOML key.
pub(crate) fn join_key(path: &str, key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let key = if bare {
        key.to_string()
    } else {
        format!("\"{}\"", key.replace('\\', "\\\\").replace('"', "\\\""))
    };
    if path.is_empty() {
        key
    } else {
        format!("{path}.{key}")
    }
}

/// The canonical forms of every prefix of a key path, shortest first:
/// `a.b[2].c` -> `a`, `a.b`, `a.b[2]`, `a.b[2].c`. Spaces around dots are ignored and
/// quoted segments (`a."b.c"`) are kept whole.
fn path_prefixes(path: &str) -> Vec<String> {
    let mut prefixes = Vec::new();
    let mut current = String::new();
    let mut chars = path.trim().chars().peekable();
    while chars.peek().is_some() {
        // One key segment: quoted, or bare up to '.' or '['.
        while chars.peek() == Some(&' ') {
            chars.next();
        }
        let mut name = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            let mut escaped = false;
            for c in chars.by_ref() {
                match (escaped, c) {
                    (false, '\\') => escaped = true,
                    (false, '"') => break,
                    _ => {
                        name.push(c);
                        escaped = false;
                    }
                }
            }
        } else {
            while let Some(&c) = chars.peek() {
                if c == '.' || c == '[' {
                    break;
                }
                name.push(c);
                chars.next();
            }
        }
        let name = name.trim();
        if !name.is_empty() {
            current = join_key(&current, name);
            prefixes.push(current.clone());
        }
        // Any number of [index] suffixes.
        while chars.peek() == Some(&'[') {
            chars.next();
            let index: String = chars.by_ref().take_while(|&c| c != ']').collect();
            current = format!("{current}[{}]", index.trim());
            prefixes.push(current.clone());
        }
        while chars.peek() == Some(&' ') {
            chars.next();
        }
        if chars.peek() == Some(&'.') {
            chars.next();
        }
    }
    prefixes
}

/// For a syntax error (no tree to walk): the key written on the line of `offset`, else the
/// last key written above it in the same table, else that table's header path, else "".
/// Lines inside an unclosed `[...]`/`{...}` value belong to its key. A heuristic: lines
/// inside multi-line strings are not recognised as such.
fn nearest_key(text: &str, offset: usize) -> String {
    let (line, _) = line_column(text, offset);
    let mut table = String::new();
    let mut last_key: Option<String> = None;
    let mut depth = 0usize;
    for (i, raw_line) in text.lines().take(line).enumerate() {
        let l = raw_line.trim();
        let on_error_line = i + 1 == line;
        if depth > 0 {
            // Continuation of a multi-line array or inline table.
            depth = bracket_depth(l, depth);
        } else if l.starts_with('[') {
            let inner = l.trim_start_matches('[');
            let inner = inner.split(']').next().unwrap_or("");
            if let Some(path) = key_of(inner) {
                table = path;
                last_key = None;
            }
            if on_error_line {
                return table;
            }
        } else {
            if let Some(k) = written_key(l, on_error_line) {
                last_key = Some(k);
            }
            if let Some((_, value)) = l.split_once('=') {
                depth = bracket_depth(value, 0);
            }
        }
    }
    match last_key {
        Some(k) if table.is_empty() => k,
        Some(k) => format!("{table}.{k}"),
        None => table,
    }
}

/// Bracket depth after `line`, starting from `depth`: `[`/`{` open, `]`/`}` close; brackets
/// in one-line strings and comments do not count.
fn bracket_depth(line: &str, mut depth: usize) -> usize {
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for c in line.chars() {
        match quote {
            Some(q) => {
                if escaped {
                    escaped = false;
                } else if c == '\\' && q == '"' {
                    escaped = true;
                } else if c == q {
                    quote = None;
                }
            }
            None => match c {
                '"' | '\'' => quote = Some(c),
                '#' => break,
                '[' | '{' => depth += 1,
                ']' | '}' => depth = depth.saturating_sub(1),
                _ => {}
            },
        }
    }
    depth
}

/// The key assigned on a (trimmed) line: the text before `=`; on the error line, if it has
/// no `=`, also its first word when that starts like a key name (a letter, `_` or a quote,
/// so that numbers continuing a multi-line array are not taken for keys).
fn written_key(line: &str, on_error_line: bool) -> Option<String> {
    if let Some((k, _)) = line.split_once('=') {
        return key_of(k);
    }
    let word = line.split_whitespace().next()?;
    let starts_like_a_key = word
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || c == '"' || c == '\'');
    if on_error_line && starts_like_a_key {
        key_of(word)
    } else {
        None
    }
}

/// Canonical form of a written (possibly dotted, possibly quoted) key, or None if `s` does
/// not look like one.
fn key_of(s: &str) -> Option<String> {
    let mut out = String::new();
    for segment in s.split('.') {
        let seg = segment.trim();
        let name = if seg.len() >= 2
            && ((seg.starts_with('"') && seg.ends_with('"'))
                || (seg.starts_with('\'') && seg.ends_with('\'')))
        {
            &seg[1..seg.len() - 1]
        } else if !seg.is_empty()
            && seg
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            seg
        } else {
            return None;
        };
        out = join_key(&out, name);
    }
    Some(out)
}

/// All whitespace runs (newlines included) collapsed to single spaces.
fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `y` of serde's "missing field `y`".
fn missing_field(message: &str) -> Option<String> {
    let rest = message.strip_prefix("missing field `")?;
    Some(rest.split('`').next()?.to_string())
}

/// serde/toml wording made to speak TOML: "struct Foo" -> "a table", "sequence" -> "array",
/// "map" -> "table"; "did you mean" added to unknown keys; duplicate keys explained. Also
/// for serde errors raised after parsing, on values kept as written.
pub(crate) fn explain(message: &str) -> String {
    let mut m = message.to_string();
    while let Some(at) = m.find("expected struct ") {
        let name_start = at + "expected struct ".len();
        let name_len = m[name_start..]
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(m.len() - name_start);
        m.replace_range(at..name_start + name_len, "expected a table");
    }
    m = m
        .replace("expected a sequence", "expected an array")
        .replace("invalid type: sequence", "invalid type: array")
        .replace("invalid type: map", "invalid type: table")
        .replace(", expected nothing", ", expected the end of the value")
        .replace(" as i128,", ",");
    if m == "floating-point number overflowed" {
        m.push_str(", expected a magnitude below 1.8e308");
    }
    if m == "integer number overflowed" {
        m.push_str(", expected an integer within the 64-bit range");
    }
    if m == "invalid datetime" {
        m.push_str(", expected RFC 3339 such as 1979-05-27T07:32:00Z");
    }
    if m == "duplicate key" {
        m.push_str(" (each key may be defined only once per table)");
    }
    if let Some(suggestion) = did_you_mean(&m) {
        m.push_str(&format!(" (did you mean `{suggestion}`?)"));
    }
    m
}

/// For "unknown field `x`, expected one of `a`, `b`": the closest expected name, if close
/// ([`closest`]).
fn did_you_mean(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (unknown, rest) = rest.split_once('`')?;
    let (_, expected) = rest.split_once("expected")?;
    closest(unknown, expected.split('`').skip(1).step_by(2)).map(str::to_string)
}

/// The candidate nearest `word`, if near: Levenshtein distance at most a third of the
/// longer name, and at least 1 allowed (`mas_kg` -> `mass_kg`, `quadxx` -> `quadx`).
pub(crate) fn closest<'a>(
    word: &str,
    candidates: impl Iterator<Item = &'a str>,
) -> Option<&'a str> {
    candidates
        .map(|candidate| (levenshtein(word, candidate), candidate))
        .filter(|(d, c)| *d <= (word.chars().count().max(c.chars().count()) / 3).max(1))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Edit distance (insertions, deletions, substitutions) between two strings, by characters.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_characters_from_one() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        // "é" is two bytes; the '=' after "bé " is the 4th character of line 2.
        assert_eq!(line_column(text, 10), (2, 4));
        // Out of range and mid-character offsets are clamped, not a panic.
        assert_eq!(line_column(text, 1000), (3, 1));
        assert_eq!(line_column(text, 8), (2, 2));
    }

    #[test]
    fn path_prefixes_are_canonical() {
        assert_eq!(
            path_prefixes("a . b[2].c"),
            vec!["a", "a.b", "a.b[2]", "a.b[2].c"]
        );
        assert_eq!(path_prefixes("a.\"b.c\""), vec!["a", "a.\"b.c\""]);
        assert!(path_prefixes("").is_empty());
    }

    #[test]
    fn levenshtein_of_a_typo_is_one() {
        assert_eq!(levenshtein("mas_kg", "mass_kg"), 1);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(levenshtein("kitten", "sitting"), 3);
    }

    #[test]
    fn nearest_key_inside_a_multi_line_array_is_the_array() {
        let text = "[mass]\nv = [1.0,\n  2.0 3.0]\n";
        assert_eq!(nearest_key(text, text.find("3.0").unwrap()), "mass.v");
    }

    #[test]
    fn nearest_key_of_an_unclosed_array_is_the_array() {
        // The parser reports the line after `[0.029`; that line's own key is not to blame.
        let text = "[mass]\nixx_kgm2 = [0.029 # ] in a comment\niyy_kgm2 = 0.029\n";
        assert_eq!(
            nearest_key(text, text.find("iyy").unwrap()),
            "mass.ixx_kgm2"
        );
        let text = "[mass]\nv = \"[\"\niyy_kgm2 0.029\n";
        assert_eq!(
            nearest_key(text, text.find("iyy").unwrap()),
            "mass.iyy_kgm2"
        );
    }

    #[test]
    fn written_as_table_tells_tables_from_values() {
        let text = "[sensors.imu]\nrate_hz = 1.0\nv = { a = 1 }\n[[p]]\nk = 1\n";
        assert_eq!(written_as_table(text, "sensors"), Some(true));
        assert_eq!(written_as_table(text, "sensors.imu"), Some(true));
        assert_eq!(written_as_table(text, "sensors.imu.rate_hz"), Some(false));
        assert_eq!(written_as_table(text, "sensors.imu.v"), Some(true));
        assert_eq!(written_as_table(text, "p"), Some(false));
        assert_eq!(written_as_table(text, "p[0].k"), Some(false));
        assert_eq!(written_as_table(text, "mass"), None);
        assert_eq!(written_as_table("= not toml", "mass"), None);
    }

    #[test]
    fn locate_points_at_the_value_or_the_nearest_parent() {
        let text = "name = \"x\"\n[mass]\nmass_kg = -1.5\n";
        let e = locate("f.toml", text, &ValidationError::new("mass.mass_kg", "bad"));
        assert_eq!((e.line, e.column), (3, 11));
        let e = locate("f.toml", text, &ValidationError::new("mass.nope", "bad"));
        assert_eq!((e.line, e.column, e.key.as_str()), (2, 1, "mass.nope"));
        let e = locate("f.toml", text, &ValidationError::new("nope.x", "bad"));
        assert_eq!((e.line, e.column), (1, 1));
    }
}
