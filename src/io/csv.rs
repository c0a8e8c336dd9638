//! `timeseries.csv` of one vehicle: a buffered writer whose header and rows both come from the
//! column tables of [`super::columns`]; rows are formatted without allocating.

use super::columns::{BENCH, CHAIN, Column, Format, LINK, MULTIROTOR, ROTOR};
use crate::error::{Error, Result};
use crate::sim::{SampleRef, Vehicle};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes one vehicle's `timeseries.csv`.
pub struct CsvWriter {
    out: BufWriter<File>,
    path: PathBuf,
    link: bool,
    chain: bool,
}

fn cell(o: &mut impl Write, f: Format, v: f64) -> std::io::Result<()> {
    match f {
        Format::Time => write!(o, "{v:.6}"),
        Format::Float => write!(o, "{v:.6e}"),
        Format::Precise => write!(o, "{v:.9e}"),
        Format::Int => write!(o, "{}", v as i64),
    }
}

fn cells<S>(o: &mut impl Write, cols: &[Column<S>], s: &S, first: bool) -> std::io::Result<()> {
    for (k, c) in cols.iter().enumerate() {
        if !(first && k == 0) {
            o.write_all(b",")?;
        }
        cell(o, c.format, (c.get)(s))?;
    }
    Ok(())
}

impl CsvWriter {
    /// Creates `path` and writes the header for `vehicle`.
    pub fn create(path: &Path, vehicle: &Vehicle) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let link = vehicle.link().is_some();
        let chain = vehicle.link().is_some_and(|l| l.chain.is_some());
        let mut header: Vec<String> = match vehicle.sample() {
            SampleRef::Bench(_) => BENCH.iter().map(|c| c.name.to_string()).collect(),
            SampleRef::Multirotor(_) => MULTIROTOR.iter().map(|c| c.name.to_string()).collect(),
        };
        for i in 1..=vehicle.rotors().len() {
            header.extend(ROTOR.iter().map(|c| format!("rotor{i}_{}", c.name)));
        }
        if link {
            header.extend(LINK.iter().map(|c| c.name.to_string()));
        }
        if chain {
            header.extend(CHAIN.iter().map(|c| c.name.to_string()));
        }
        let mut out = BufWriter::with_capacity(1 << 16, file);
        writeln!(out, "{}", header.join(",")).map_err(|e| Error::io(path, e))?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
            link,
            chain,
        })
    }

    /// Appends the vehicle's current sample.
    pub fn row(&mut self, vehicle: &Vehicle) -> Result<()> {
        let o = &mut self.out;
        let r = (|| -> std::io::Result<()> {
            match vehicle.sample() {
                SampleRef::Bench(s) => cells(o, BENCH, s, true)?,
                SampleRef::Multirotor(s) => cells(o, MULTIROTOR, s, true)?,
            }
            for r in vehicle.rotors() {
                cells(o, ROTOR, r, false)?;
            }
            if self.link {
                cells(o, LINK, &vehicle.link().copied().unwrap_or_default(), false)?;
            }
            if self.chain {
                let c = vehicle.link().and_then(|l| l.chain).unwrap_or_default();
                cells(o, CHAIN, &c, false)?;
            }
            o.write_all(b"\n")
        })();
        r.map_err(|e| Error::io(&self.path, e))
    }

    /// Flushes the buffer.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}
