//! `timeseries.csv` of one vehicle: a buffered writer whose header and rows both come from the
//! column tables of [`super::columns`]; rows are formatted without allocating.

use super::columns::{Format, Layout};
use crate::error::{Error, Result};
use crate::sim::Vehicle;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes one vehicle's `timeseries.csv`.
pub(crate) struct CsvWriter {
    out: BufWriter<File>,
    path: PathBuf,
    layout: Layout,
}

fn cell(o: &mut impl Write, f: Format, v: f64) -> std::io::Result<()> {
    match f {
        Format::Time => write!(o, "{v:.6}"),
        Format::Float => write!(o, "{v:.6e}"),
        Format::Precise => write!(o, "{v:.9e}"),
        Format::Int => write!(o, "{}", v as i64),
    }
}

impl CsvWriter {
    /// Creates `path` and writes the header for `vehicle`.
    pub(crate) fn create(path: &Path, vehicle: &Vehicle) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let layout = Layout::of(vehicle);
        let mut out = BufWriter::with_capacity(1 << 16, file);
        writeln!(out, "{}", layout.names().join(",")).map_err(|e| Error::io(path, e))?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
            layout,
        })
    }

    /// Appends the vehicle's current sample.
    pub(crate) fn row(&mut self, vehicle: &Vehicle) -> Result<()> {
        let o = &mut self.out;
        let formats = self.layout.formats();
        let mut k = 0;
        let mut r = Ok(());
        self.layout.visit(vehicle, |v| {
            if r.is_ok() {
                if k > 0 {
                    r = o.write_all(b",");
                }
                if r.is_ok() {
                    r = cell(o, formats[k], v);
                }
            }
            k += 1;
        });
        r.and_then(|()| o.write_all(b"\n"))
            .map_err(|e| Error::io(&self.path, e))
    }
    /// Flushes the buffer.
    pub(crate) fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}
