//! The pose tables, built once: in memory for the process (a sweep's runs share one table, the
//! first run that needs it builds it while the others wait) and on disk across processes.
//!
//! A table is keyed by a 64-bit FNV-1a hash of what it depends on: [`TABLE_VERSION`] (raised
//! whenever the integration or the file layout changes), both coils' windings (every turn's
//! shape, size and axial place: the part of a coil file that M depends on — editing a coil's
//! resistance or frequency keeps its table) and the three axes. The file
//! `mutual-<key>.bin` holds a magic number, the version, the key, the axes, the values and a
//! trailing FNV-1a checksum of everything before it; a file that fails any of these checks
//! (truncated, corrupt, another version) is rebuilt and rewritten (atomically: a temporary
//! file, then a rename).
//!
//! Where: `$DRONECOIL_CACHE_DIR`, else `$XDG_CACHE_HOME/dronecoil`, else
//! `$HOME/.cache/dronecoil`; `DRONECOIL_CACHE_DIR=off` (or no home) keeps tables in memory
//! only. Clear it by deleting the folder (`dronecoil cache --clear`).

use super::coil::{Axis, Coil, MutualTable};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// Version of the tables' integration and file layout.
pub const TABLE_VERSION: u32 = 1;

const MAGIC: &[u8; 8] = b"DCMUTUAL";

/// How a table was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableSource {
    /// Integrated now.
    Built,
    /// Read from the disk cache.
    Disk,
    /// Already in this process's memory.
    Memory,
}

type Cell = Arc<OnceLock<(Arc<MutualTable>, TableSource)>>;

fn memory() -> &'static Mutex<HashMap<u64, Cell>> {
    static M: OnceLock<Mutex<HashMap<u64, Cell>>> = OnceLock::new();
    M.get_or_init(Default::default)
}

/// The cache folder, or `None` when the disk cache is off.
pub fn cache_dir() -> Option<PathBuf> {
    match std::env::var_os("DRONECOIL_CACHE_DIR") {
        Some(v) if v == "off" => None,
        Some(v) if !v.is_empty() => Some(PathBuf::from(v)),
        _ => std::env::var_os("XDG_CACHE_HOME")
            .filter(|v| !v.is_empty())
            .map(|x| PathBuf::from(x).join("dronecoil"))
            .or_else(|| {
                std::env::var_os("HOME")
                    .filter(|v| !v.is_empty())
                    .map(|h| PathBuf::from(h).join(".cache").join("dronecoil"))
            }),
    }
}

fn push_f64(bytes: &mut Vec<u8>, v: f64) {
    bytes.extend_from_slice(&v.to_le_bytes());
}

fn push_axes(bytes: &mut Vec<u8>, axes: &[Axis; 3]) {
    for a in axes {
        push_f64(bytes, a.start);
        push_f64(bytes, a.end);
        push_f64(bytes, a.step);
    }
}

/// The key of the table between `tx` and `rx` over `axes` (gap, offset, tilt).
pub(crate) fn table_key(tx: &Coil, rx: &Coil, axes: &[Axis; 3]) -> u64 {
    let mut bytes = Vec::with_capacity(256);
    bytes.extend_from_slice(&TABLE_VERSION.to_le_bytes());
    for coil in [tx, rx] {
        bytes.extend_from_slice(&(coil.turns.len() as u64).to_le_bytes());
        for t in &coil.turns {
            match *t {
                super::coil::Turn::Circle { radius_m, z_m } => {
                    bytes.push(0);
                    push_f64(&mut bytes, radius_m);
                    push_f64(&mut bytes, z_m);
                }
                super::coil::Turn::Rect { sx_m, sy_m, z_m } => {
                    bytes.push(1);
                    push_f64(&mut bytes, sx_m);
                    push_f64(&mut bytes, sy_m);
                    push_f64(&mut bytes, z_m);
                }
            }
        }
    }
    push_axes(&mut bytes, axes);
    crate::util::hash::fnv1a64(&bytes)
}

fn file_of(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("mutual-{key:016x}.bin"))
}

fn encode(key: u64, table: &MutualTable) -> Vec<u8> {
    let values = table.values();
    let mut b = Vec::with_capacity(8 + 4 + 8 + 72 + 8 + 8 * values.len() + 8);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&TABLE_VERSION.to_le_bytes());
    b.extend_from_slice(&key.to_le_bytes());
    push_axes(&mut b, &[table.gap, table.offset, table.tilt]);
    b.extend_from_slice(&(values.len() as u64).to_le_bytes());
    for v in values {
        push_f64(&mut b, *v);
    }
    let sum = crate::util::hash::fnv1a64(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    b
}

/// Decodes a cache file; `None` for anything but the table of `key` over `axes`.
fn decode(bytes: &[u8], key: u64, axes: &[Axis; 3]) -> Option<MutualTable> {
    let body_len = bytes.len().checked_sub(8)?;
    let (body, sum) = bytes.split_at(body_len);
    if crate::util::hash::fnv1a64(body).to_le_bytes() != sum {
        return None;
    }
    let mut expected = Vec::with_capacity(100);
    expected.extend_from_slice(MAGIC);
    expected.extend_from_slice(&TABLE_VERSION.to_le_bytes());
    expected.extend_from_slice(&key.to_le_bytes());
    push_axes(&mut expected, axes);
    let rest = body.strip_prefix(expected.as_slice())?;
    let (count, values) = rest.split_at_checked(8)?;
    let count = u64::from_le_bytes(count.try_into().ok()?) as usize;
    if values.len() != count.checked_mul(8)? {
        return None;
    }
    let values: Vec<f64> = values
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    if values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    MutualTable::from_values(axes[0], axes[1], axes[2], values)
}

/// Writes a cache file atomically; a failure only costs the next process a rebuild.
fn store(dir: &Path, key: u64, table: &MutualTable) {
    let path = file_of(dir, key);
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let ok = std::fs::create_dir_all(dir).is_ok()
        && std::fs::write(&tmp, encode(key, table)).is_ok()
        && std::fs::rename(&tmp, &path).is_ok();
    if !ok {
        let _ = std::fs::remove_file(&tmp);
    }
}

/// The table between `tx` and `rx` over `axes`: from memory, else from the disk cache, else
/// integrated (and stored in both).
pub fn table(tx: &Coil, rx: &Coil, axes: [Axis; 3]) -> (Arc<MutualTable>, TableSource) {
    let key = table_key(tx, rx, &axes);
    let cell = {
        let mut m = memory().lock().unwrap_or_else(|e| e.into_inner());
        m.entry(key).or_default().clone()
    };
    let mut first = false;
    let (table, source) = cell.get_or_init(|| {
        first = true;
        let dir = cache_dir();
        if let Some(d) = &dir
            && let Ok(bytes) = std::fs::read(file_of(d, key))
            && let Some(t) = decode(&bytes, key, &axes)
        {
            return (Arc::new(t), TableSource::Disk);
        }
        let t = MutualTable::build(tx, rx, axes[0], axes[1], axes[2]);
        if let Some(d) = &dir {
            store(d, key, &t);
        }
        (Arc::new(t), TableSource::Built)
    });
    let source = if first { *source } else { TableSource::Memory };
    (table.clone(), source)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes() -> [Axis; 3] {
        [
            Axis {
                start: 0.05,
                end: 0.08,
                step: 0.01,
            },
            Axis {
                start: 0.0,
                end: 0.03,
                step: 0.01,
            },
            Axis {
                start: 0.0,
                end: 0.3,
                step: 0.1,
            },
        ]
    }

    fn coil(radius_m: f64) -> Coil {
        let src = format!(
            "[coil]\nname = \"t\"\nshape = \"circular\"\nmean_radius_m = {radius_m}\nturns_radial = 2\nturns_axial = 1\npitch_m = 0.005\nwire_radius_m = 0.001\nresistance_ohm = 0.1\nresonant_frequency_hz = 85000.0\n"
        );
        Coil::from_source(Path::new("t.toml"), &src).unwrap()
    }

    #[test]
    fn a_file_round_trips_and_any_damage_is_refused() {
        let (tx, rx) = (coil(0.1), coil(0.05));
        let key = table_key(&tx, &rx, &axes());
        let [g, o, t] = axes();
        let table = MutualTable::build(&tx, &rx, g, o, t);
        let bytes = encode(key, &table);
        let back = decode(&bytes, key, &axes()).unwrap();
        assert_eq!(back.values(), table.values());
        // Truncated, one bit flipped, another key, other axes: all refused.
        assert!(decode(&bytes[..bytes.len() - 9], key, &axes()).is_none());
        let mut flipped = bytes.clone();
        flipped[100] ^= 1;
        assert!(decode(&flipped, key, &axes()).is_none());
        assert!(decode(&bytes, key ^ 1, &axes()).is_none());
        let mut other = axes();
        other[0].end = 0.09;
        assert!(decode(&bytes, key, &other).is_none());
    }

    #[test]
    fn the_key_follows_the_windings_and_the_axes_only() {
        let (tx, rx) = (coil(0.1), coil(0.05));
        let k = table_key(&tx, &rx, &axes());
        assert_ne!(k, table_key(&coil(0.1001), &rx, &axes()));
        assert_ne!(k, table_key(&rx, &tx, &axes()));
        let mut other = axes();
        other[2].step = 0.05;
        assert_ne!(k, table_key(&tx, &rx, &other));
        // A coil that differs only in resistance has the same windings, so the same table.
        let mut r = coil(0.1);
        r.spec.resistance_ohm = 0.2;
        assert_eq!(k, table_key(&r, &rx, &axes()));
    }
}
