//! Airframe variants: a file whose top level has `extends = "NAME_OR_PATH"` is its base
//! airframe with the file's own keys merged over it, so a variant writes only what differs.
//!
//! May use: [`crate::config`] and the rest of [`crate::airframe`]; nothing above physics.
//!
//! * The base: a built-in airframe name (`"quadx"`), else the path of an airframe file
//!   relative to the extending file's directory. A base may extend another; a chain that
//!   comes back to a file already in it is an error. A built-in airframe extends only
//!   built-in ones.
//! * The merge (the rule of Cargo's configuration files and of TOML-layered tools): a table
//!   in the variant is merged key by key into the base's table of the same name, recursively;
//!   any other value (a number, a string, an array, an array of tables such as
//!   `[[propulsors]]`) replaces the base's. So `[sensors.rangefinder]` adds a rangefinder
//!   and keeps the base's `[sensors.imu]`, while one `[[propulsors]]` entry replaces all of
//!   the base's propulsors. Nothing can be removed from the base.
//! * The merged document is checked as one airframe file (unknown keys rejected, the same
//!   validation); an error names the file whose value the merged document holds there (the
//!   variant's for a key it writes or one under an array it replaced, else the base's), with that
//!   file's line and column ([`crate::config::written_as_table`], [`crate::config::relocate`]).
//!   Errors of the `extends` key itself (not a string, an unknown name, an unreadable file, a
//!   cycle) are located at it.

use super::{AirframeConfig, builtin, builtin_names, did_you_mean};
use crate::config::{self, ConfigError, ValidationError};
use std::path::{Path, PathBuf};

/// The longest chain of bases followed.
const MAX_DEPTH: usize = 16;

/// One file of a variant chain.
#[derive(Clone, Debug)]
struct Layer {
    file: String,
    text: String,
}

/// An airframe document: one file, or a variant and its bases merged.
#[derive(Clone, Debug)]
pub(super) struct Document {
    /// The files, the one given first, its base after it.
    layers: Vec<Layer>,
    /// The merged TOML of a variant; None for a file that extends nothing.
    merged: Option<String>,
}

/// Where airframe text comes from: what its relative base paths resolve against.
#[derive(Clone, Copy, Debug)]
pub(super) enum Origin<'a> {
    /// The file at this path (bases relative to its directory).
    File(&'a Path),
    /// Text from elsewhere, bases relative to this directory.
    Dir(&'a Path),
    /// A built-in airframe: built-in bases only.
    Builtin,
}

impl Document {
    /// The document of airframe text `text`, named `file` in messages, from `origin`.
    pub(super) fn load(file: &str, text: &str, origin: Origin) -> Result<Self, ConfigError> {
        let mut layers = vec![Layer {
            file: file.to_string(),
            text: text.to_string(),
        }];
        let Some((target, own)) = extends_of(file, text)? else {
            return Ok(Document {
                layers,
                merged: None,
            });
        };
        let (path, dir) = match origin {
            Origin::File(p) => (Some(p), Some(parent(p))),
            Origin::Dir(d) => (None, Some(d.to_path_buf())),
            Origin::Builtin => (None, None),
        };
        let mut tables = vec![own];
        let mut chain = vec![identity(file, path)];
        let (mut from, mut target, mut dir) = (0usize, target, dir);
        loop {
            let base = find_base(&layers[from], &target, dir.as_deref())?;
            let id = identity(&base.label, base.path.as_deref());
            let caller = &layers[from];
            if chain.contains(&id) || chain.len() > MAX_DEPTH {
                chain.push(id);
                return Err(at_extends(
                    caller,
                    format!(
                        "a cycle of bases (or more than {MAX_DEPTH}): {}",
                        chain.join(" -> ")
                    ),
                ));
            }
            chain.push(id);
            layers.push(Layer {
                file: base.label.clone(),
                text: base.text.clone(),
            });
            from = layers.len() - 1;
            dir = base.path.as_deref().map(parent);
            match extends_of(&base.label, &base.text)? {
                Some((next, own)) => {
                    tables.push(own);
                    target = next;
                }
                None => {
                    // the root of the chain: a whole airframe (a syntax error is its own)
                    tables.push(config::from_str(&base.label, &base.text)?);
                    break;
                }
            }
        }
        let mut merged = tables.pop().unwrap_or_default();
        while let Some(over) = tables.pop() {
            merge(&mut merged, over);
        }
        let merged = toml::to_string(&merged).map_err(|e| ConfigError {
            file: file.to_string(),
            line: 1,
            column: 1,
            key: "extends".into(),
            message: format!("cannot merge the airframe over its base: {e}"),
        })?;
        Ok(Document {
            layers,
            merged: Some(merged),
        })
    }

    /// The airframe as written (merged), with errors located in the file that has the key.
    pub(super) fn parse(&self) -> Result<AirframeConfig, ConfigError> {
        match &self.merged {
            None => config::from_str(&self.layers[0].file, &self.layers[0].text),
            Some(text) => config::from_str("<merged>", text).map_err(|e| {
                let layer = self.owner(&e.key);
                config::relocate(&e, text, &layer.file, &layer.text)
            }),
        }
    }

    /// A validation error located in the file that has its key.
    pub(super) fn locate(&self, e: &ValidationError) -> ConfigError {
        let layer = self.owner(&e.key_path);
        config::locate(&layer.file, &layer.text, e)
    }

    /// The layer whose value the merged document holds at `key_path`: down the path's
    /// prefixes, the first layer (variant first) that writes each; a value that is not a
    /// table replaced everything below it, so its writer owns the rest of the path; past
    /// the last prefix anyone writes, the writer of that one.
    fn owner(&self, key_path: &str) -> &Layer {
        let mut candidates: Vec<&Layer> = self.layers.iter().collect();
        let mut owner = &self.layers[0];
        for prefix in config::key_prefixes(key_path) {
            let writers: Vec<(&Layer, bool)> = candidates
                .iter()
                .filter_map(|l| config::written_as_table(&l.text, &prefix).map(|t| (*l, t)))
                .collect();
            let Some(&(first, table)) = writers.first() else {
                break;
            };
            owner = first;
            if !table {
                break;
            }
            candidates = writers.into_iter().map(|(l, _)| l).collect();
        }
        owner
    }
}

/// A base airframe found.
struct Base {
    label: String,
    text: String,
    /// Its file; None for a built-in.
    path: Option<PathBuf>,
}

/// The `extends` of a document and the rest of its top level; None for a document without
/// one, or one that is not TOML (its syntax error is reported by the plain parse).
fn extends_of(file: &str, text: &str) -> Result<Option<(String, toml::Table)>, ConfigError> {
    let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
        return Ok(None);
    };
    match table.remove("extends") {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some((s, table))),
        Some(_) => Err(config::locate(
            file,
            text,
            &ValidationError::new(
                "extends",
                "must be a string: a built-in airframe name or the path of an airframe file",
            ),
        )),
    }
}

/// The base `target` names, for the layer `caller` (its relative paths from `dir`).
fn find_base(caller: &Layer, target: &str, dir: Option<&Path>) -> Result<Base, ConfigError> {
    if let Some(text) = builtin(target) {
        return Ok(Base {
            label: format!("<built-in airframe {target}>"),
            text: text.to_string(),
            path: None,
        });
    }
    let names = builtin_names().join(", ");
    let near = did_you_mean(target);
    let Some(dir) = dir else {
        return Err(at_extends(
            caller,
            format!(
                "unknown airframe `{target}`{near}: a built-in airframe extends only built-in ones \
                 ({names})"
            ),
        ));
    };
    let path = dir.join(target);
    if !path.is_file() {
        return Err(at_extends(
            caller,
            format!(
                "unknown airframe `{target}`{near}: neither a built-in airframe ({names}) nor a file \
                 ({} does not exist)",
                path.display()
            ),
        ));
    }
    let text = config::read(&path).map_err(|e| at_extends(caller, e.message))?;
    Ok(Base {
        label: path.display().to_string(),
        text,
        path: Some(path),
    })
}

/// An error at the `extends` key of `layer`.
fn at_extends(layer: &Layer, message: String) -> ConfigError {
    config::locate(
        &layer.file,
        &layer.text,
        &ValidationError::new("extends", message),
    )
}

/// The directory of a file (`.` for a bare file name).
fn parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What tells two files of a chain apart: a file's canonical path, a built-in's label.
fn identity(label: &str, path: Option<&Path>) -> String {
    match path.and_then(|p| std::fs::canonicalize(p).ok()) {
        Some(p) => p.display().to_string(),
        None => label.to_string(),
    }
}

/// `over` merged into `base`: tables key by key, recursively; anything else replaces.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn tables_merge_key_by_key_and_other_values_replace() {
        let mut base = table("a = 1\nxs = [1, 2]\n[t]\nu = 1\nv = 2\n[[p]]\nk = 1\n[[p]]\nk = 2\n");
        merge(
            &mut base,
            table("xs = [3]\n[t]\nv = 20\nw = 30\n[[p]]\nk = 9\n"),
        );
        assert_eq!(
            base,
            table("a = 1\nxs = [3]\n[t]\nu = 1\nv = 20\nw = 30\n[[p]]\nk = 9\n")
        );
    }
}
