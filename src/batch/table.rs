//! The run table: one row per run, `run` first, then the dispersed values, the outcome and
//! the metrics; written as CSV (`runs.csv`) and Parquet (`runs.parquet`), and journalled
//! row by row while the campaign flies (`runs.partial.csv`) so an interrupted batch
//! resumes without redoing a finished run.
//!
//! May use: the rest of [`crate::batch`] (the column types); nothing of [`crate::link`].
//!
//! Cells are kept as the text the CSV holds: numbers in Rust's shortest round-trip form, so
//! a row read back from the journal is the row that was written, bit for bit, and the
//! Parquet values parsed from it are the run's own.

use super::campaign::ValueKind;
use parquet::basic::{ConvertedType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::fs::{File, OpenOptions};
use std::io::{self, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

/// One column of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub kind: ValueKind,
    /// May be empty (a metric never reached).
    pub optional: bool,
}

/// A row: the run index and its cells after `run`, as text.
pub type Row = (u64, Vec<String>);

fn other(e: impl std::fmt::Display) -> io::Error {
    io::Error::other(e.to_string())
}

/// The header line's names.
fn header(columns: &[Column]) -> Vec<String> {
    std::iter::once("run".to_string())
        .chain(columns.iter().map(|c| c.name.clone()))
        .collect()
}

/// The journal of finished runs, appended and flushed one row at a time.
pub struct Journal {
    writer: csv::Writer<File>,
}

impl Journal {
    /// Open `path` for appending; a new file gets the header. Returns the rows already
    /// there (a resumed campaign), after cutting off a last row that was half written when
    /// the campaign was interrupted. A journal of other columns is refused.
    pub fn open(path: &Path, columns: &[Column]) -> io::Result<(Journal, Vec<Row>)> {
        let names = header(columns);
        let mut rows = Vec::new();
        let mut keep = 0u64;
        if path.exists() {
            let mut reader = csv::ReaderBuilder::new()
                .has_headers(true)
                .from_path(path)
                .map_err(other)?;
            let found: Vec<String> = reader
                .headers()
                .map_err(other)?
                .iter()
                .map(String::from)
                .collect();
            if found != names {
                return Err(other(format!(
                    "{} holds another campaign's runs (columns {:?}, this campaign's {:?})",
                    path.display(),
                    found,
                    names
                )));
            }
            keep = reader.position().byte();
            let mut record = csv::StringRecord::new();
            loop {
                match reader.read_record(&mut record) {
                    Ok(true) if record.len() == names.len() => {
                        let Ok(run) = record[0].parse::<u64>() else {
                            break;
                        };
                        rows.push((run, record.iter().skip(1).map(String::from).collect()));
                        keep = reader.position().byte();
                    }
                    _ => break,
                }
            }
            // a record counts only when its line ended
            let text_len = std::fs::metadata(path)?.len();
            if keep < text_len {
                let bytes = std::fs::read(path)?;
                if bytes.get(keep as usize - 1) != Some(&b'\n') {
                    // the last kept record had no newline yet: it may be cut short
                    rows.pop();
                    keep = bytes[..keep as usize - 1]
                        .iter()
                        .rposition(|b| *b == b'\n')
                        .map_or(0, |p| p as u64 + 1);
                }
            }
        }
        let mut file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(false)
            .open(path)?;
        file.set_len(keep)?;
        file.seek(SeekFrom::Start(keep))?;
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        if keep == 0 {
            writer.write_record(&names).map_err(other)?;
            writer.flush()?;
        }
        Ok((Journal { writer }, rows))
    }

    /// Append one finished run, on disk before this returns.
    pub fn append(&mut self, row: &Row) -> io::Result<()> {
        let run = row.0.to_string();
        self.writer
            .write_record(std::iter::once(run.as_str()).chain(row.1.iter().map(String::as_str)))
            .map_err(other)?;
        self.writer.flush()
    }
}

/// Read a finished table (`runs.csv` of a shard) with these columns.
pub fn read_csv(path: &Path, columns: &[Column]) -> io::Result<Vec<Row>> {
    let names = header(columns);
    let mut reader = csv::Reader::from_path(path).map_err(other)?;
    let found: Vec<String> = reader
        .headers()
        .map_err(other)?
        .iter()
        .map(String::from)
        .collect();
    if found != names {
        return Err(other(format!(
            "{} holds another campaign's runs (its columns differ)",
            path.display()
        )));
    }
    let mut rows = Vec::new();
    for (n, record) in reader.records().enumerate() {
        let record =
            record.map_err(|e| other(format!("{}: row {}: {e}", path.display(), n + 1)))?;
        let run = record[0].parse::<u64>().map_err(|_| {
            other(format!(
                "{}: row {}: run `{}`",
                path.display(),
                n + 1,
                &record[0]
            ))
        })?;
        rows.push((run, record.iter().skip(1).map(String::from).collect()));
    }
    Ok(rows)
}

/// Write the table as CSV, rows in the order given.
pub fn write_csv(path: &Path, columns: &[Column], rows: &[Row]) -> io::Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(other)?;
    w.write_record(header(columns)).map_err(other)?;
    for (run, cells) in rows {
        let run = run.to_string();
        w.write_record(std::iter::once(run.as_str()).chain(cells.iter().map(String::as_str)))
            .map_err(other)?;
    }
    w.flush()
}

/// Write the table as Parquet: `run` INT64, reals DOUBLE, whole numbers INT64, text UTF-8;
/// an optional column's empty cells are nulls. One row group.
pub fn write_parquet(path: &Path, columns: &[Column], rows: &[Row]) -> io::Result<()> {
    let field = |name: &str, kind: ValueKind, optional: bool| -> io::Result<Arc<Type>> {
        let (physical, converted) = match kind {
            ValueKind::Real => (PhysicalType::DOUBLE, ConvertedType::NONE),
            ValueKind::Whole => (PhysicalType::INT64, ConvertedType::NONE),
            ValueKind::Text => (PhysicalType::BYTE_ARRAY, ConvertedType::UTF8),
        };
        let repetition = if optional {
            Repetition::OPTIONAL
        } else {
            Repetition::REQUIRED
        };
        Type::primitive_type_builder(name, physical)
            .with_converted_type(converted)
            .with_repetition(repetition)
            .build()
            .map(Arc::new)
            .map_err(other)
    };
    let mut fields = vec![field("run", ValueKind::Whole, false)?];
    for c in columns {
        fields.push(field(&c.name, c.kind, c.optional)?);
    }
    let schema = Type::group_type_builder("runs")
        .with_fields(fields)
        .build()
        .map_err(other)?;
    let props = Arc::new(WriterProperties::builder().build());
    let mut writer =
        SerializedFileWriter::new(File::create(path)?, Arc::new(schema), props).map_err(other)?;
    let mut group = writer.next_row_group().map_err(other)?;
    let mut index = 0usize;
    while let Some(mut col) = group.next_column().map_err(other)? {
        if index == 0 {
            let runs: Vec<i64> = rows.iter().map(|(r, _)| *r as i64).collect();
            col.typed::<Int64Type>()
                .write_batch(&runs, None, None)
                .map_err(other)?;
        } else {
            let c = &columns[index - 1];
            let cells: Vec<&str> = rows
                .iter()
                .map(|(_, cells)| cells[index - 1].as_str())
                .collect();
            let present: Vec<&str> = cells.iter().copied().filter(|s| !s.is_empty()).collect();
            let levels: Vec<i16> = cells.iter().map(|s| i16::from(!s.is_empty())).collect();
            let def = c.optional.then_some(levels.as_slice());
            let values: Vec<&str> = if c.optional { present } else { cells };
            match c.kind {
                ValueKind::Real => {
                    let v: Vec<f64> = parse_cells(&values, index)?;
                    col.typed::<DoubleType>()
                        .write_batch(&v, def, None)
                        .map_err(other)?;
                }
                ValueKind::Whole => {
                    let v: Vec<i64> = parse_cells(&values, index)?;
                    col.typed::<Int64Type>()
                        .write_batch(&v, def, None)
                        .map_err(other)?;
                }
                ValueKind::Text => {
                    let v: Vec<ByteArray> = values.iter().map(|s| ByteArray::from(*s)).collect();
                    col.typed::<ByteArrayType>()
                        .write_batch(&v, def, None)
                        .map_err(other)?;
                }
            }
        }
        col.close().map_err(other)?;
        index += 1;
    }
    group.close().map_err(other)?;
    writer.close().map_err(other)?;
    Ok(())
}

/// A column's numbers from their cells.
fn parse_cells<T: std::str::FromStr>(cells: &[&str], index: usize) -> io::Result<Vec<T>> {
    cells
        .iter()
        .map(|s| {
            s.parse()
                .map_err(|_| other(format!("cell `{s}` of column {index} is not a number")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn cols() -> Vec<Column> {
        vec![
            Column {
                name: "x".into(),
                kind: ValueKind::Real,
                optional: false,
            },
            Column {
                name: "m".into(),
                kind: ValueKind::Real,
                optional: true,
            },
        ]
    }

    /// A journal cut mid-row (an interrupted campaign) gives back its whole rows only, and
    /// appending after it leaves a well-formed file.
    #[test]
    fn a_journal_cut_mid_row_keeps_its_whole_rows() {
        let dir = std::env::temp_dir().join(format!("sixdof-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("runs.partial.csv");
        let _ = std::fs::remove_file(&p);
        {
            let (mut j, rows) = Journal::open(&p, &cols()).unwrap();
            assert!(rows.is_empty());
            j.append(&(3, vec!["0.1".into(), "".into()])).unwrap();
            j.append(&(1, vec!["2.5".into(), "7".into()])).unwrap();
        }
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(b"2,0.3").unwrap(); // half a row, no newline
        drop(f);
        let (mut j, rows) = Journal::open(&p, &cols()).unwrap();
        assert_eq!(
            rows,
            vec![
                (3, vec!["0.1".into(), "".into()]),
                (1, vec!["2.5".into(), "7".into()])
            ]
        );
        j.append(&(2, vec!["0.3".into(), "1".into()])).unwrap();
        drop(j);
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(text, "run,x,m\n3,0.1,\n1,2.5,7\n2,0.3,1\n");
        let other_cols = vec![Column {
            name: "y".into(),
            kind: ValueKind::Real,
            optional: false,
        }];
        assert!(
            Journal::open(&p, &other_cols).is_err(),
            "another campaign's journal is refused"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
