//! A run's `timeseries.csv` read back as named numeric columns, for the figures.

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
            for (col, cell) in values.iter_mut().zip(rec.iter()) {
                col.push(cell.trim().parse().unwrap_or(f64::NAN));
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
