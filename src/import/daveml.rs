//! AIAA S-119 (DAVE-ML 2.0) models: `variableDef`, `breakpointDef`, `griddedTableDef`,
//! `function` and `calculation` (MathML-2 content markup) read into the expression engine
//! ([`crate::expr`]) in the model's own units and names, and the file's `checkData`
//! static shots run against it.
//!
//! May use: [`crate::expr`] and the rest of [`crate::import`].
//!
//! Semantics (ANSI/AIAA S-119-2011, sec. 5): a `variableDef` is an input (`isInput`), a
//! constant (`initialValue` and nothing else), or defined by its `calculation` or by the
//! `function` whose `dependentVarRef` names it; `minValue` and `maxValue` limit its value
//! (an input's too). A `function` is a gridded table over its `independentVarRef`s, in order
//! (one per `bpRef` of the table, the last fastest in its `dataTable`), linear in each, the
//! inputs limited to the reference's `min` and `max` and held at the table's ends
//! (`extrapolate="neither"`, the default). An element or attribute value outside this (an
//! ungridded table, states, other interpolations or extrapolations, a MathML operator not
//! listed in [`mathml`]) is an error naming it and its line: nothing is read as zero.

use super::ImportError;
use super::xml::Element;
use crate::expr::{Binary, Compiler, Expr, GriddedTable, Unary};
use std::collections::HashMap;

/// One `variableDef`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub var_id: String,
    pub units: String,
    pub initial: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub is_input: bool,
    pub is_output: bool,
    /// The calculation or function that defines it (None for an input or a constant).
    pub definition: Option<Expr>,
    pub line: usize,
}

/// One signal of a check case: a variable's name, units and value (with the tolerance of
/// a check output).
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    pub name: String,
    pub units: String,
    pub value: f64,
    pub tol: Option<f64>,
}

/// One `staticShot`.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticShot {
    pub name: String,
    pub inputs: Vec<Signal>,
    pub outputs: Vec<Signal>,
    pub line: usize,
}

/// A DAVE-ML file read in full.
#[derive(Clone, Debug)]
pub struct Model {
    pub file: String,
    /// The `fileHeader` name.
    pub title: String,
    pub version: String,
    pub variables: Vec<Variable>,
    /// Gridded tables by their name in the expressions.
    pub tables: Vec<(String, GriddedTable)>,
    pub shots: Vec<StaticShot>,
}

/// The outcome of one check output.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckResult {
    pub shot: String,
    pub signal: String,
    pub expected: f64,
    pub got: f64,
    pub tol: f64,
}

impl CheckResult {
    pub fn passed(&self) -> bool {
        (self.got - self.expected).abs() <= self.tol
    }
}

fn number(file: &str, e: &Element, s: &str) -> Result<f64, ImportError> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| ImportError::at(file, e, format!("`{}` is not a finite number", s.trim())))
}

fn numbers(file: &str, e: &Element) -> Result<Vec<f64>, ImportError> {
    e.text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| number(file, e, t))
        .collect()
}

fn attr_number(file: &str, e: &Element, key: &str) -> Result<Option<f64>, ImportError> {
    e.attr(key).map(|v| number(file, e, v)).transpose()
}

fn required<'a>(file: &str, e: &'a Element, key: &str) -> Result<&'a str, ImportError> {
    e.attr(key).ok_or_else(|| {
        ImportError::at(file, e, format!("<{}> needs its `{key}` attribute", e.name))
    })
}

impl Model {
    /// Read a DAVE-ML document (`file` names it in errors).
    pub fn parse(file: &str, text: &str) -> Result<Model, ImportError> {
        let root = super::xml::parse(file, text)?;
        if root.name != "DAVEfunc" {
            return Err(ImportError::at(
                file,
                &root,
                format!("<{}> is not a DAVE-ML model (<DAVEfunc>)", root.name),
            ));
        }
        let mut m = Model {
            file: file.to_string(),
            title: String::new(),
            version: String::new(),
            variables: Vec::new(),
            tables: Vec::new(),
            shots: Vec::new(),
        };
        let mut breakpoints: HashMap<String, Vec<f64>> = HashMap::new();
        let mut gridded: HashMap<String, (Vec<String>, Vec<f64>, usize)> = HashMap::new();
        let mut functions: Vec<&Element> = Vec::new();
        for e in &root.children {
            match e.name.as_str() {
                "fileHeader" => {
                    m.title = e.attr("name").unwrap_or_default().to_string();
                    m.version = e
                        .first("fileVersion")
                        .map(|v| v.text.trim().to_string())
                        .unwrap_or_default();
                }
                "variableDef" => m.variables.push(variable(file, e)?),
                "breakpointDef" => {
                    let id = required(file, e, "bpID")?;
                    let vals = e.first("bpVals").ok_or_else(|| {
                        ImportError::at(file, e, "<breakpointDef> without <bpVals>")
                    })?;
                    breakpoints.insert(id.to_string(), numbers(file, vals)?);
                }
                "griddedTableDef" => {
                    let id = required(file, e, "gtID")?;
                    gridded.insert(id.to_string(), gridded_table(file, e)?);
                }
                "function" => functions.push(e),
                "checkData" => {
                    for s in &e.children {
                        match s.name.as_str() {
                            "staticShot" => m.shots.push(static_shot(file, s)?),
                            other => return Err(unsupported(file, s, other)),
                        }
                    }
                }
                other => return Err(unsupported(file, e, other)),
            }
        }
        for f in functions {
            m.function(file, f, &breakpoints, &mut gridded)?;
        }
        Ok(m)
    }

    /// One `function`: a table lookup defining its dependent variable.
    fn function(
        &mut self,
        file: &str,
        f: &Element,
        breakpoints: &HashMap<String, Vec<f64>>,
        gridded: &mut HashMap<String, (Vec<String>, Vec<f64>, usize)>,
    ) -> Result<(), ImportError> {
        let mut inputs = Vec::new();
        let mut dependent = None;
        let mut definition = None;
        for c in &f.children {
            match c.name.as_str() {
                "description" | "provenance" => {}
                "independentVarRef" => {
                    if let Some(x) = c.attr("extrapolate").filter(|x| *x != "neither") {
                        return Err(ImportError::at(
                            file,
                            c,
                            format!(
                                "extrapolate=\"{x}\" is not supported (only \"neither\": held at the table's ends)"
                            ),
                        ));
                    }
                    if let Some(i) = c.attr("interpolate").filter(|i| *i != "linear") {
                        return Err(ImportError::at(
                            file,
                            c,
                            format!("interpolate=\"{i}\" is not supported (only \"linear\")"),
                        ));
                    }
                    let id = required(file, c, "varID")?.to_string();
                    let (lo, hi) = (attr_number(file, c, "min")?, attr_number(file, c, "max")?);
                    inputs.push((id, lo, hi));
                }
                "dependentVarRef" => dependent = Some(required(file, c, "varID")?.to_string()),
                "functionDefn" => {
                    for d in &c.children {
                        match d.name.as_str() {
                            "griddedTableRef" => {
                                definition = Some(required(file, d, "gtID")?.to_string())
                            }
                            "griddedTableDef" => {
                                let id = d
                                    .attr("gtID")
                                    .map(str::to_string)
                                    .unwrap_or_else(|| format!("table_line{}", d.line));
                                gridded.insert(id.clone(), gridded_table(file, d)?);
                                definition = Some(id);
                            }
                            "description" | "provenance" => {}
                            other => return Err(unsupported(file, d, other)),
                        }
                    }
                }
                other => return Err(unsupported(file, c, other)),
            }
        }
        let dependent = dependent
            .ok_or_else(|| ImportError::at(file, f, "<function> without <dependentVarRef>"))?;
        let gt =
            definition.ok_or_else(|| ImportError::at(file, f, "<function> without a table"))?;
        let (bp_ids, values, line) = gridded
            .get(&gt)
            .cloned()
            .ok_or_else(|| ImportError::at(file, f, format!("no griddedTableDef `{gt}`")))?;
        let mut axes = Vec::new();
        for id in &bp_ids {
            axes.push(breakpoints.get(id).cloned().ok_or_else(|| {
                ImportError::new(file, line, format!("bpRef `{id}` names no breakpointDef"))
            })?);
        }
        if axes.len() != inputs.len() {
            return Err(ImportError::at(
                file,
                f,
                format!(
                    "the table has {} dimensions but the function {} independentVarRefs",
                    axes.len(),
                    inputs.len()
                ),
            ));
        }
        let table = GriddedTable::new(axes, values)
            .map_err(|e| ImportError::new(file, line, format!("table `{gt}`: {}", e.message)))?;
        let table_name = format!("table_{}", ident(&gt));
        if !self.tables.iter().any(|(n, _)| *n == table_name) {
            self.tables.push((table_name.clone(), table));
        }
        let args = inputs
            .into_iter()
            .map(|(id, lo, hi)| {
                let x = Expr::Var(id);
                match (lo, hi) {
                    (Some(lo), Some(hi)) => Expr::clamp(x, lo, hi),
                    (Some(lo), None) => Expr::binary(Binary::Max, x, Expr::Number(lo)),
                    (None, Some(hi)) => Expr::binary(Binary::Min, x, Expr::Number(hi)),
                    (None, None) => x,
                }
            })
            .collect();
        let v = self
            .variables
            .iter_mut()
            .find(|v| v.var_id == dependent)
            .ok_or_else(|| {
                ImportError::at(
                    file,
                    f,
                    format!("dependentVarRef `{dependent}` names no variableDef"),
                )
            })?;
        if v.definition.is_some() {
            return Err(ImportError::at(
                file,
                f,
                format!("`{dependent}` is defined twice (a calculation and a function)"),
            ));
        }
        v.definition = Some(Expr::Table(table_name, args));
        Ok(())
    }

    /// The file's name without its directory.
    pub fn file_name(&self) -> &str {
        self.file.rsplit(['/', '\\']).next().unwrap_or(&self.file)
    }

    /// The variable by varID.
    pub fn variable(&self, var_id: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.var_id == var_id)
    }

    /// The variable by its (S-119 standard) name.
    pub fn named(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The model as expression definitions in its own names (varIDs) and units: inputs and
    /// constants as they are, limits applied, each defined variable its calculation or
    /// table. `prefix` goes before every varID and table name.
    pub fn definitions(&self, prefix: &str) -> Result<Vec<(String, Expr)>, ImportError> {
        let mut out = Vec::new();
        for v in &self.variables {
            let value = match (&v.definition, v.is_input, v.initial) {
                (Some(d), _, _) => rename(d, prefix),
                (None, true, _) => continue,
                (None, false, Some(c)) => Expr::Number(c),
                (None, false, None) => {
                    return Err(ImportError::new(
                        &self.file,
                        v.line,
                        format!(
                            "variable `{}` has no value: no calculation, no function and no initialValue",
                            v.var_id
                        ),
                    ));
                }
            };
            out.push((
                format!("{prefix}{}", v.var_id),
                limited(value, v.min, v.max),
            ));
        }
        Ok(out)
    }

    /// A compiler holding the model: the inputs (limited by their minValue and maxValue)
    /// read from slots `{prefix}{varID}_in`, every other variable a definition.
    fn compiler(&self) -> Result<Compiler, ImportError> {
        let mut c = Compiler::new();
        let err = |line: usize, e: crate::expr::ExprError| {
            ImportError::new(&self.file, line, e.to_string())
        };
        for v in self.variables.iter().filter(|v| v.is_input) {
            c.input(&format!("{}_in", ident(&v.var_id)))
                .map_err(|e| err(v.line, e))?;
            c.define(
                &ident(&v.var_id),
                limited(Expr::Var(format!("{}_in", ident(&v.var_id))), v.min, v.max),
            )
            .map_err(|e| err(v.line, e))?;
        }
        for (name, t) in &self.tables {
            c.table(name, t.clone()).map_err(|e| err(1, e))?;
        }
        for (name, e) in self.definitions("")? {
            let line = self.variable(&name).map_or(1, |v| v.line);
            c.define(&ident(&name), rename(&e, ""))
                .map_err(|e| err(line, e))?;
        }
        Ok(c)
    }

    /// Run every static shot: each check output against the model evaluated at the shot's
    /// inputs (inputs it does not give at their initialValue, else 0). Errors: a signal that
    /// names no variable, or in other units than the variable's.
    pub fn run_checks(&self) -> Result<Vec<CheckResult>, ImportError> {
        let inputs: Vec<&Variable> = self.variables.iter().filter(|v| v.is_input).collect();
        let outputs: Vec<String> = self
            .shots
            .iter()
            .flat_map(|s| s.outputs.iter().map(|o| o.name.clone()))
            .collect();
        let mut out_ids = Vec::new();
        for o in &outputs {
            let v = self.named(o).or_else(|| self.variable(o)).ok_or_else(|| {
                ImportError::new(
                    &self.file,
                    1,
                    format!("check output `{o}` names no variable"),
                )
            })?;
            out_ids.push(ident(&v.var_id));
        }
        out_ids.sort();
        out_ids.dedup();
        let wanted: Vec<&str> = out_ids.iter().map(String::as_str).collect();
        let compiled = self
            .compiler()?
            .compile(&wanted)
            .map_err(|e| ImportError::new(&self.file, 1, e.to_string()))?;
        let mut results = Vec::new();
        for shot in &self.shots {
            let mut r = compiled.program.registers();
            for (k, v) in inputs.iter().enumerate() {
                r[k] = v.initial.unwrap_or(0.0);
            }
            for s in &shot.inputs {
                let k = inputs
                    .iter()
                    .position(|v| v.name == s.name || v.var_id == s.name)
                    .ok_or_else(|| {
                        ImportError::new(
                            &self.file,
                            shot.line,
                            format!("check input `{}` names no input variable", s.name),
                        )
                    })?;
                units_match(&self.file, shot.line, s, inputs[k])?;
                r[k] = s.value;
            }
            compiled.program.run(&mut r);
            for o in &shot.outputs {
                let v = self
                    .named(&o.name)
                    .or_else(|| self.variable(&o.name))
                    .expect("checked");
                units_match(&self.file, shot.line, o, v)?;
                let slot = compiled.outputs[wanted
                    .iter()
                    .position(|w| *w == ident(&v.var_id))
                    .expect("wanted")];
                results.push(CheckResult {
                    shot: shot.name.clone(),
                    signal: o.name.clone(),
                    expected: o.value,
                    got: r[slot.index()],
                    tol: o.tol.unwrap_or(0.0),
                });
            }
        }
        Ok(results)
    }
}

fn units_match(file: &str, line: usize, s: &Signal, v: &Variable) -> Result<(), ImportError> {
    if s.units.is_empty() || s.units == v.units {
        Ok(())
    } else {
        Err(ImportError::new(
            file,
            line,
            format!(
                "check signal `{}` is in `{}`, its variable in `{}`",
                s.name, s.units, v.units
            ),
        ))
    }
}

/// A name the expression engine accepts: letters, digits and `_`.
pub fn ident(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.chars().next().is_none_or(|c| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

/// `e` with every variable and table name `n` renamed `{prefix}{ident(n)}`.
pub fn rename(e: &Expr, prefix: &str) -> Expr {
    match e {
        Expr::Number(v) => Expr::Number(*v),
        Expr::Var(n) => Expr::Var(format!("{prefix}{}", ident(n))),
        Expr::Unary(f, a) => Expr::unary(*f, rename(a, prefix)),
        Expr::Binary(f, a, b) => Expr::binary(*f, rename(a, prefix), rename(b, prefix)),
        Expr::Select(c, a, b) => {
            Expr::select(rename(c, prefix), rename(a, prefix), rename(b, prefix))
        }
        Expr::Table(n, args) => Expr::Table(
            format!("{prefix}{}", ident(n)),
            args.iter().map(|a| rename(a, prefix)).collect(),
        ),
    }
}

/// `value` limited to `[min, max]` where given.
fn limited(value: Expr, min: Option<f64>, max: Option<f64>) -> Expr {
    match (min, max) {
        (Some(lo), Some(hi)) => Expr::clamp(value, lo, hi),
        (Some(lo), None) => Expr::binary(Binary::Max, value, Expr::Number(lo)),
        (None, Some(hi)) => Expr::binary(Binary::Min, value, Expr::Number(hi)),
        (None, None) => value,
    }
}

fn unsupported(file: &str, e: &Element, what: &str) -> ImportError {
    ImportError::at(
        file,
        e,
        format!("<{what}> is not supported by this importer"),
    )
}

fn variable(file: &str, e: &Element) -> Result<Variable, ImportError> {
    let mut v = Variable {
        name: required(file, e, "name")?.to_string(),
        var_id: required(file, e, "varID")?.to_string(),
        units: e.attr("units").unwrap_or("nd").to_string(),
        initial: attr_number(file, e, "initialValue")?,
        min: attr_number(file, e, "minValue")?,
        max: attr_number(file, e, "maxValue")?,
        is_input: false,
        is_output: false,
        definition: None,
        line: e.line,
    };
    for c in &e.children {
        match c.name.as_str() {
            "description" | "isStdAIAA" | "provenance" => {}
            "isInput" => v.is_input = true,
            "isOutput" => v.is_output = true,
            "calculation" => {
                let math = c
                    .first("math")
                    .ok_or_else(|| ImportError::at(file, c, "<calculation> without <math>"))?;
                let body = math
                    .children
                    .first()
                    .ok_or_else(|| ImportError::at(file, math, "empty <math>"))?;
                v.definition = Some(mathml(file, body)?);
            }
            other => return Err(unsupported(file, c, other)),
        }
    }
    Ok(v)
}

/// A `griddedTableDef`: its bpRef IDs, its values and its line.
fn gridded_table(file: &str, e: &Element) -> Result<(Vec<String>, Vec<f64>, usize), ImportError> {
    let mut ids = Vec::new();
    let mut values = None;
    for c in &e.children {
        match c.name.as_str() {
            "description" | "provenance" => {}
            "breakpointRefs" => {
                for b in &c.children {
                    match b.name.as_str() {
                        "bpRef" => ids.push(required(file, b, "bpID")?.to_string()),
                        other => return Err(unsupported(file, b, other)),
                    }
                }
            }
            "dataTable" => values = Some(numbers(file, c)?),
            other => return Err(unsupported(file, c, other)),
        }
    }
    let values =
        values.ok_or_else(|| ImportError::at(file, e, "<griddedTableDef> without <dataTable>"))?;
    Ok((ids, values, e.line))
}

fn signals(file: &str, e: &Element, with_tol: bool) -> Result<Vec<Signal>, ImportError> {
    let mut out = Vec::new();
    for s in &e.children {
        if s.name != "signal" {
            return Err(unsupported(file, s, &s.name));
        }
        let text = |n: &str| s.first(n).map(|x| x.text.trim().to_string());
        let name = text("signalName")
            .or_else(|| text("varID"))
            .ok_or_else(|| ImportError::at(file, s, "<signal> without <signalName>"))?;
        let value_el = s
            .first("signalValue")
            .ok_or_else(|| ImportError::at(file, s, "<signal> without <signalValue>"))?;
        let tol = match s.first("tol") {
            Some(t) if with_tol => Some(number(file, t, &t.text)?),
            _ => None,
        };
        out.push(Signal {
            name,
            units: text("signalUnits").unwrap_or_default(),
            value: number(file, value_el, &value_el.text)?,
            tol,
        });
    }
    Ok(out)
}

fn static_shot(file: &str, e: &Element) -> Result<StaticShot, ImportError> {
    let mut shot = StaticShot {
        name: e.attr("name").unwrap_or_default().to_string(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        line: e.line,
    };
    for c in &e.children {
        match c.name.as_str() {
            "description" | "internalValues" => {}
            "checkInputs" => shot.inputs = signals(file, c, false)?,
            "checkOutputs" => shot.outputs = signals(file, c, true)?,
            other => return Err(unsupported(file, c, other)),
        }
    }
    Ok(shot)
}

/// MathML-2 content markup as S-119 uses it: `ci`, `cn`, `apply` of `plus minus times
/// divide power abs floor ceiling exp ln log root sin cos tan sec csc cot arcsin arccos
/// arctan max min quotient rem eq neq gt geq lt leq and or not xor`, the `atan2` csymbol,
/// and `piecewise` (its `piece`s and `otherwise`).
pub fn mathml(file: &str, e: &Element) -> Result<Expr, ImportError> {
    match e.name.as_str() {
        "ci" => Ok(Expr::Var(e.text.trim().to_string())),
        "cn" => {
            if let Some(t) = e.attr("type").filter(|t| *t != "real" && *t != "integer") {
                return Err(ImportError::at(
                    file,
                    e,
                    format!("<cn type=\"{t}\"> is not supported"),
                ));
            }
            Ok(Expr::Number(number(file, e, &e.text)?))
        }
        "piecewise" => {
            let mut pieces = Vec::new();
            let mut otherwise = None;
            for c in &e.children {
                match c.name.as_str() {
                    "piece" => {
                        if c.children.len() != 2 {
                            return Err(ImportError::at(
                                file,
                                c,
                                "<piece> needs a value and a condition",
                            ));
                        }
                        pieces.push((mathml(file, &c.children[0])?, mathml(file, &c.children[1])?));
                    }
                    "otherwise" => {
                        let v = c
                            .children
                            .first()
                            .ok_or_else(|| ImportError::at(file, c, "empty <otherwise>"))?;
                        otherwise = Some(mathml(file, v)?);
                    }
                    other => return Err(unsupported(file, c, other)),
                }
            }
            let mut out = otherwise.ok_or_else(|| {
                ImportError::at(
                    file,
                    e,
                    "a <piecewise> without <otherwise> is not supported (its value where no piece holds is undefined)",
                )
            })?;
            for (value, condition) in pieces.into_iter().rev() {
                out = Expr::select(condition, value, out);
            }
            Ok(out)
        }
        "apply" => {
            let (op, args) = e
                .children
                .split_first()
                .ok_or_else(|| ImportError::at(file, e, "empty <apply>"))?;
            // an apply that only wraps a piecewise
            if op.name == "piecewise" && args.is_empty() {
                return mathml(file, op);
            }
            let a: Vec<Expr> = args
                .iter()
                .map(|x| mathml(file, x))
                .collect::<Result<_, _>>()?;
            apply(file, e, op, a)
        }
        other => Err(unsupported(file, e, other)),
    }
}

fn apply(file: &str, e: &Element, op: &Element, mut a: Vec<Expr>) -> Result<Expr, ImportError> {
    let n = a.len();
    let arity = |k: usize| {
        if n == k {
            Ok(())
        } else {
            Err(ImportError::at(
                file,
                op,
                format!(
                    "<{}> takes {k} argument{}, got {n}",
                    op.name,
                    if k == 1 { "" } else { "s" }
                ),
            ))
        }
    };
    let unary = |f: Unary, a: &mut Vec<Expr>| -> Result<Expr, ImportError> {
        arity(1)?;
        Ok(Expr::unary(f, a.remove(0)))
    };
    let binary = |f: Binary, a: &mut Vec<Expr>| -> Result<Expr, ImportError> {
        arity(2)?;
        let b = a.remove(1);
        Ok(Expr::binary(f, a.remove(0), b))
    };
    let chain = |f: Binary, a: Vec<Expr>| {
        Expr::chain(f, a)
            .ok_or_else(|| ImportError::at(file, op, format!("<{}> without arguments", op.name)))
    };
    let recip = |x: Expr| Expr::binary(Binary::Div, Expr::Number(1.0), x);
    Ok(match op.name.as_str() {
        "plus" => chain(Binary::Add, a)?,
        "times" => chain(Binary::Mul, a)?,
        "minus" if n == 1 => Expr::unary(Unary::Neg, a.remove(0)),
        "minus" => binary(Binary::Sub, &mut a)?,
        "divide" => binary(Binary::Div, &mut a)?,
        "power" => binary(Binary::Pow, &mut a)?,
        "quotient" => Expr::unary(Unary::Trunc, binary(Binary::Div, &mut a)?),
        "rem" => binary(Binary::Rem, &mut a)?,
        "max" => chain(Binary::Max, a)?,
        "min" => chain(Binary::Min, a)?,
        "abs" => unary(Unary::Abs, &mut a)?,
        "floor" => unary(Unary::Floor, &mut a)?,
        "ceiling" => unary(Unary::Ceil, &mut a)?,
        "exp" => unary(Unary::Exp, &mut a)?,
        "ln" => unary(Unary::Ln, &mut a)?,
        "log" if op.children.is_empty() && e.first("logbase").is_none() => {
            unary(Unary::Log10, &mut a)?
        }
        "root" if e.first("degree").is_none() => unary(Unary::Sqrt, &mut a)?,
        "sin" => unary(Unary::Sin, &mut a)?,
        "cos" => unary(Unary::Cos, &mut a)?,
        "tan" => unary(Unary::Tan, &mut a)?,
        "sec" => recip(unary(Unary::Cos, &mut a)?),
        "csc" => recip(unary(Unary::Sin, &mut a)?),
        "cot" => recip(unary(Unary::Tan, &mut a)?),
        "arcsin" => unary(Unary::Asin, &mut a)?,
        "arccos" => unary(Unary::Acos, &mut a)?,
        "arctan" => unary(Unary::Atan, &mut a)?,
        "eq" => binary(Binary::Eq, &mut a)?,
        "neq" => binary(Binary::Ne, &mut a)?,
        "gt" => binary(Binary::Gt, &mut a)?,
        "geq" => binary(Binary::Ge, &mut a)?,
        "lt" => binary(Binary::Lt, &mut a)?,
        "leq" => binary(Binary::Le, &mut a)?,
        "and" => chain(Binary::And, a)?,
        "or" => chain(Binary::Or, a)?,
        "xor" => chain(Binary::Xor, a)?,
        "not" => unary(Unary::Not, &mut a)?,
        "csymbol" if op.text.trim() == "atan2" => binary(Binary::Atan2, &mut a)?,
        other => return Err(unsupported(file, op, other)),
    })
}
