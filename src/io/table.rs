//! A run's `timeseries.csv` read back as named numeric columns (for the figures and the
//! identification): an empty cell is NaN, anything else that is not a number an error at its
//! line and column.

use crate::error::{Error, Result};
use std::path::Path;

/// Named columns of a CSV of numbers.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    names: Vec<String>,
    values: Vec<Vec<f64>>,
}

impl Columns {
    /// Reads `path` (a header, then at least two rows of numbers; an empty cell is NaN).
    pub fn read(path: &Path) -> Result<Self> {
        let bad = |line: u64, m: String| Error::Invalid {
            path: path.to_path_buf(),
            line: Some(line as usize),
            field: "timeseries.csv".into(),
            message: m,
        };
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let mut r = csv::Reader::from_reader(std::io::BufReader::new(file));
        let names: Vec<String> = r
            .headers()
            .map_err(|e| bad(1, e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut values = vec![Vec::new(); names.len()];
        for rec in r.records() {
            let rec = rec.map_err(|e| bad(e.position().map_or(0, |p| p.line()), e.to_string()))?;
            let line = rec.position().map_or(0, |p| p.line()) as usize;
            for (k, (col, cell)) in values.iter_mut().zip(rec.iter()).enumerate() {
                let cell = cell.trim();
                let v = if cell.is_empty() {
                    f64::NAN
                } else {
                    cell.parse().map_err(|_| Error::Toml {
                        path: path.to_path_buf(),
                        line,
                        column: k + 1,
                        message: format!("`{cell}` in column `{}` is not a number", names[k]),
                    })?
                };
                col.push(v);
            }
        }
        let rows = values.first().map_or(0, Vec::len);
        if rows < 2 {
            return Err(bad(
                rows as u64 + 2,
                format!("{rows} rows of data: a figure needs at least 2 (a run cut short?)"),
            ));
        }
        Ok(Self { names, values })
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column `name`, if the table has it.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i].as_slice())
    }

    /// Rotors in the table (`rotor1_…`, `rotor2_…`, …).
    pub fn rotors(&self) -> usize {
        (1..)
            .take_while(|i| self.get(&format!("rotor{i}_current_a")).is_some())
            .count()
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.values.first().map_or(0, Vec::len)
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
