//! Time series as CSV: a header row, one row per sample, numeric columns.
//!
//! `simulate` writes them and `identify` reads them (pipeline.md); a rig's own CSV works the
//! same. Reading accepts a UTF-8 byte-order mark and Windows line endings, and refuses
//! duplicate column names, empty files, ragged rows and entries that are not finite numbers,
//! naming the file, the row (1-based, counting the header as row 1) and the column.

use crate::error::{Error, InputError, Result};
use crate::io::artifact::{read_bytes, write_text_atomic};
use std::fmt::Write as _;
use std::path::Path;

/// Named numeric columns of equal length.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    /// Column names, in file order.
    pub names: Vec<String>,
    /// Column data, `columns[j][i]` is sample `i` of column `j`.
    pub columns: Vec<Vec<f64>>,
}

impl TimeSeries {
    /// An empty series with these column names.
    pub fn with_names(names: Vec<String>) -> Self {
        let columns = vec![Vec::new(); names.len()];
        TimeSeries { names, columns }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column called `name`, or a bad-input error listing the columns that exist.
    pub fn column(&self, name: &str) -> Result<&[f64], InputError> {
        self.names.iter().position(|n| n == name).map(|j| self.columns[j].as_slice()).ok_or_else(
            || {
                InputError::new(format!(
                    "no column `{name}`; the columns are: {}",
                    self.names.join(", ")
                ))
                .field(format!("column {name}"))
            },
        )
    }

    /// Appends one row (one value per column).
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        for (col, &v) in self.columns.iter_mut().zip(row) {
            col.push(v);
        }
    }

    /// The CSV text: header, then rows with the shortest representation that reads back
    /// to the same f64 (deterministic, byte-identical for identical data).
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.len() * self.names.len() * 12 + 64);
        out.push_str(&self.names.join(","));
        out.push('\n');
        for i in 0..self.len() {
            for (j, col) in self.columns.iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                let _ = write!(out, "{}", col[i]);
            }
            out.push('\n');
        }
        out
    }

    /// Writes the series atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_text_atomic(path, &self.to_csv())
    }

    /// Parses CSV text (errors carry no file name; [`TimeSeries::read`] adds it).
    pub fn parse(text: &str) -> Result<Self, InputError> {
        Self::parse_keeping(text, &|_| true)
    }

    /// [`TimeSeries::parse`], except that a column for which `needed` is false and that holds
    /// an entry that is not a finite number is left out of the series instead of refusing
    /// the file (a rig's record often carries a label, a date or a status column that the
    /// command does not use). Columns that are needed are read strictly.
    pub fn parse_keeping(text: &str, needed: &dyn Fn(&str) -> bool) -> Result<Self, InputError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(InputError::new("empty file, expected a CSV header row and samples"));
        }
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| InputError::new(format!("cannot read the CSV header: {e}")))?
            .clone();
        let names: Vec<String> = headers.iter().map(str::to_string).collect();
        if let [only] = names.as_slice() {
            // One column whose name holds another separator: not a comma-separated file.
            let found = [(';', "semicolons"), ('\t', "tabs"), ('|', "vertical bars")]
                .into_iter()
                .find(|(c, _)| only.contains(*c));
            if let Some((c, what)) = found {
                return Err(InputError::new(format!(
                    "the header is one column `{only}`: the file looks separated by {what} \
                     ({c:?}), expected commas"
                ))
                .field("header")
                .hint(
                    "write the file with ',' between the columns (and '.' as the decimal point)",
                ));
            }
        }
        // Linear time: a header of 100,000 columns is checked at once.
        let mut seen = std::collections::HashSet::with_capacity(names.len());
        for (j, name) in names.iter().enumerate() {
            if name.is_empty() {
                return Err(
                    InputError::new(format!("column {} has an empty name", j + 1)).field("header")
                );
            }
            if !seen.insert(name.as_str()) {
                return Err(
                    InputError::new(format!("column name `{name}` appears twice")).field("header")
                );
            }
        }
        let mut ts = TimeSeries::with_names(names);
        // Columns not needed that turned out not to be numeric: left out at the end.
        let mut dropped = vec![false; ts.names.len()];
        for (i, record) in reader.records().enumerate() {
            let row = i + 2;
            let record = record.map_err(|e| InputError::new(format!("row {row}: {e}")))?;
            if record.len() != ts.names.len() {
                return Err(InputError::new(format!(
                    "row {row} has {} fields, the header has {}",
                    record.len(),
                    ts.names.len()
                )));
            }
            for (j, field) in record.iter().enumerate() {
                if dropped[j] {
                    continue;
                }
                let v = match field.parse::<f64>() {
                    Ok(v) if v.is_finite() => v,
                    _ if !needed(&ts.names[j]) => {
                        dropped[j] = true;
                        continue;
                    }
                    Ok(_) => {
                        return Err(InputError::new(format!(
                            "row {row}: expected a finite number, found `{field}`"
                        ))
                        .field(format!("column {}", ts.names[j])))
                    }
                    Err(_) => {
                        return Err(InputError::new(format!(
                            "row {row}: expected a number, found `{field}`"
                        ))
                        .field(format!("column {}", ts.names[j])))
                    }
                };
                ts.columns[j].push(v);
            }
        }
        if dropped.iter().any(|d| *d) {
            let keep: Vec<usize> = (0..dropped.len()).filter(|&j| !dropped[j]).collect();
            ts = TimeSeries {
                names: keep.iter().map(|&j| ts.names[j].clone()).collect(),
                columns: keep.iter().map(|&j| std::mem::take(&mut ts.columns[j])).collect(),
            };
        }
        if ts.is_empty() {
            return Err(InputError::new("no samples after the header row"));
        }
        Ok(ts)
    }

    /// Reads a CSV file; returns the series and the file's bytes (for provenance hashes).
    pub fn read(path: &Path) -> Result<(Self, Vec<u8>)> {
        Self::read_keeping(path, &|_| true)
    }

    /// [`TimeSeries::read`] with [`TimeSeries::parse_keeping`]'s rule for the columns not
    /// `needed`.
    pub fn read_keeping(path: &Path, needed: &dyn Fn(&str) -> bool) -> Result<(Self, Vec<u8>)> {
        let bytes = read_bytes(path)?;
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            Error::from(InputError::new(format!("not UTF-8 text: {e}")).in_file(path))
        })?;
        let ts =
            TimeSeries::parse_keeping(text, needed).map_err(|e| Error::from(e.in_file(path)))?;
        Ok((ts, bytes))
    }

    /// The uniform sample time of column `t`: checks it is strictly increasing with equal
    /// steps, returning the mean step. Each step is compared with the median step (so that a
    /// gap is reported at its own row, not at the first row a mean inflated by it moves away
    /// from), to within the rounding of the stamps: 1e-6 of the step (decimal printing), or
    /// the resolution of stamps stored as 32-bit floats, 2⁻²² max|t| (two roundings of 2⁻²⁴
    /// |t| each, with a factor 2 to spare), which also covers Unix-epoch stamps (t ≈ 1.7e9 s,
    /// a double's resolution 2.4e-7 s, or microseconds printed), but never more than 1 % of a
    /// step (a gap or a jitter beyond it is not rounding).
    pub fn uniform_dt(&self) -> Result<f64, InputError> {
        let t = self.column("t")?;
        if t.len() < 2 {
            return Err(InputError::new("at least two samples are needed to know the sample time")
                .field("column t"));
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if dt.is_nan() || dt <= 0.0 {
            return Err(InputError::new(format!(
                "time must increase; first {} last {}",
                t[0],
                t[t.len() - 1]
            ))
            .field("column t"));
        }
        for i in 1..t.len() {
            let step = t[i] - t[i - 1];
            if step <= 0.0 {
                return Err(InputError::new(format!(
                    "row {}: time does not increase ({} after {})",
                    i + 2,
                    t[i],
                    t[i - 1]
                ))
                .field("column t"));
            }
        }
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        let t_max = t.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = (1e-6 * median).max((t_max * 2f64.powi(-22)).min(1e-2 * median));
        for i in 1..t.len() {
            let step = t[i] - t[i - 1];
            if (step - median).abs() > tol {
                return Err(InputError::new(format!(
                    "row {}: step {step} s differs from the median step {median} s (by more than {tol:.1e} s): samples must be uniform (a gap, or a time stamp out of place)",
                    i + 2
                ))
                .field("column t"));
            }
        }
        Ok(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_bom_and_crlf() {
        let ts = TimeSeries::parse("\u{feff}t,u,y\r\n0,1,2\r\n0.01,3,4\r\n").unwrap();
        assert_eq!(ts.names, ["t", "u", "y"]);
        assert_eq!(ts.column("y").unwrap(), &[2.0, 4.0]);
        assert!((ts.uniform_dt().unwrap() - 0.01).abs() < 1e-15);
    }

    #[test]
    fn refuses_bad_input_naming_row_and_column() {
        let e = TimeSeries::parse("t,u\n0,1\n0.01,abc\n").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("column u"));
        assert!(e.message.contains("row 3") && e.message.contains("abc"), "{e}");
        let e = TimeSeries::parse("t,u,u\n0,1,2\n").unwrap_err();
        assert!(e.message.contains("twice"), "{e}");
        let e = TimeSeries::parse("t,u\n0,NaN\n").unwrap_err();
        assert!(e.message.contains("finite"), "{e}");
        let e = TimeSeries::parse("").unwrap_err();
        assert!(e.message.contains("empty"), "{e}");
        let e = TimeSeries::parse("t,u\n0,1\n0.01\n").unwrap_err();
        assert!(e.message.contains("row 3"), "{e}");
        let e = TimeSeries::parse("t,u\n0,1\n").unwrap().column("y").unwrap_err();
        assert!(e.message.contains("t, u"), "{e}");
        let e = TimeSeries::parse("t,u\n0,1\n0.02,1\n0.01,1\n").unwrap().uniform_dt().unwrap_err();
        assert!(e.message.contains("does not increase"), "{e}");
    }

    /// Issue 17: float32 and Unix-epoch stamps are uniform; a gap is reported at its row;
    /// an unused text column does not invalidate the file.
    #[test]
    fn real_records_time_stamps_and_text_columns() {
        let f32_stamps: String =
            (0..2000).map(|i| format!("{},{}\n", (i as f32 * 0.01f32), i % 7)).collect();
        let ts = TimeSeries::parse(&format!("t,u\n{f32_stamps}")).unwrap();
        assert!((ts.uniform_dt().unwrap() - 0.01).abs() < 1e-6);
        let epoch: String =
            (0..2000).map(|i| format!("{},{}\n", 1.7e9 + i as f64 * 0.01, i % 7)).collect();
        let ts = TimeSeries::parse(&format!("t,u\n{epoch}")).unwrap();
        assert!((ts.uniform_dt().unwrap() - 0.01).abs() < 1e-9);
        // A missing sample (t = 0.05 → 0.07, row 8): reported there, not at row 3.
        let gap = "t,u\n0,1\n0.01,1\n0.02,1\n0.03,1\n0.04,1\n0.05,1\n0.07,1\n0.08,1\n";
        let e = TimeSeries::parse(gap).unwrap().uniform_dt().unwrap_err();
        assert!(e.message.starts_with("row 8:"), "{e}");
        // A status column of text: left out unless it is needed.
        let text = "t,u,status\n0,1,ok\n0.01,2,ok\n";
        let ts = TimeSeries::parse_keeping(text, &|c| c != "status").unwrap();
        assert_eq!(ts.names, ["t", "u"]);
        assert_eq!(ts.column("u").unwrap(), &[1.0, 2.0]);
        let e = TimeSeries::parse_keeping(text, &|_| true).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("column status"));
    }

    #[test]
    fn csv_round_trips_exactly() {
        let mut ts = TimeSeries::with_names(vec!["t".into(), "x".into()]);
        ts.push_row(&[0.0, 0.1 + 0.2]);
        ts.push_row(&[0.01, -1e-300]);
        let back = TimeSeries::parse(&ts.to_csv()).unwrap();
        assert_eq!(back, ts);
    }
}
