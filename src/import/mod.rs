//! Model importers: published models read from their exchange formats and written as
//! sixdof airframe files. A front end, on top beside the links: it reads files and writes
//! one, and the airframe it writes is flown by the physics like any other.
//!
//! May use: [`crate::aero`], [`crate::expr`] and [`crate::units`]; nothing from the
//! simulation or the links.
//!
//! * [`xml`]: the XML tree with line numbers the readers walk.
//! * [`daveml`]: AIAA S-119 (DAVE-ML 2.0) models and their check cases.
//! * [`airframe`]: `sixdof import daveml`: the models of one vehicle (aerodynamics, mass
//!   properties) as one airframe file, in SI, with the files' check cases run first.

pub mod airframe;
pub mod daveml;
pub mod xml;

use std::fmt;

/// Why an import failed: the file, the line and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportError {
    pub file: String,
    /// 1-based; 0 when the file could not be read.
    pub line: usize,
    pub message: String,
}

impl ImportError {
    pub fn new(file: &str, line: usize, message: impl Into<String>) -> Self {
        ImportError {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }

    /// An error at element `e`.
    pub fn at(file: &str, e: &xml::Element, message: impl Into<String>) -> Self {
        ImportError::new(file, e.line, message)
    }
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.message)
    }
}

impl std::error::Error for ImportError {}

/// `sixdof import daveml FILES --out OUT`: read every file, run its check cases (any shot
/// out of tolerance fails the import), write the airframe named `name` to `out`. Returns the
/// report printed to the user: per file its shots and their worst error against its
/// tolerance, then what went where.
pub fn import_daveml(
    files: &[std::path::PathBuf],
    out: &std::path::Path,
    name: &str,
    set: &[(String, f64)],
    source: Option<&str>,
) -> Result<String, ImportError> {
    use std::fmt::Write;
    let mut text = String::new();
    let mut models = Vec::new();
    let mut failed = Vec::new();
    for path in files {
        let file = path.display().to_string();
        let source = std::fs::read_to_string(path)
            .map_err(|e| ImportError::new(&file, 0, format!("cannot read: {e}")))?;
        let model = daveml::Model::parse(&file, &source)?;
        let results = model.run_checks()?;
        let worst = results
            .iter()
            .map(|r| (r.got - r.expected).abs() / r.tol.max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        let fails: Vec<&daveml::CheckResult> = results.iter().filter(|r| !r.passed()).collect();
        let _ = writeln!(
            text,
            "{}: {} ({}): {} check cases, {} outputs checked, {} outside tolerance{}",
            model.file_name(),
            model.title,
            model.version,
            model.shots.len(),
            results.len(),
            fails.len(),
            if results.is_empty() {
                String::new()
            } else {
                format!("; worst error {:.3} of its tolerance", worst)
            }
        );
        for r in &fails {
            failed.push(format!(
                "{}: shot {:?}: {} = {:e}, expected {:e} within {:e}",
                model.file_name(),
                r.shot,
                r.signal,
                r.got,
                r.expected,
                r.tol
            ));
        }
        models.push(model);
    }
    if !failed.is_empty() {
        return Err(ImportError::new(
            &models[0].file,
            0,
            format!(
                "{} check outputs outside their tolerance, nothing written:\n{}",
                failed.len(),
                failed.join("\n")
            ),
        ));
    }
    let mut report = airframe::Report::default();
    let toml = airframe::airframe(name, &models, set, source, &mut report)?;
    let out_name = out.display().to_string();
    std::fs::write(out, &toml)
        .map_err(|e| ImportError::new(&out_name, 0, format!("cannot write: {e}")))?;
    for l in report.lines {
        let _ = writeln!(text, "{l}");
    }
    let _ = writeln!(text, "wrote {out_name}");
    Ok(text)
}
