//! Typed errors of the library: every failure a user can cause names the file, the line (where
//! there is one) and the field at fault, or — for a run that diverges — the time, the body and the
//! quantity.

use std::path::PathBuf;

/// Everything that can go wrong while loading, validating or running a simulation.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error (in the message, not chained, so it is said once).
        cause: std::io::Error,
    },
    /// A TOML file does not parse or does not match the schema.
    #[error("{path}:{line}:{column}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// 1-based line of the fault.
        line: usize,
        /// 1-based column of the fault.
        column: usize,
        /// What is wrong (the TOML parser's or schema's words).
        message: String,
    },
    /// A URDF file does not parse.
    #[error("{path}:{line}: malformed URDF: {message}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// 1-based line of the fault (0 when the parser gave none).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A value parses but is not physical or not allowed.
    #[error("{path}{}: `{field}`: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file the value comes from.
        path: PathBuf,
        /// 1-based line of the field, when it could be located.
        line: Option<usize>,
        /// Dotted path of the field (`rotor[0].radius_m`).
        field: String,
        /// Why it is refused.
        message: String,
    },
    /// A name (link, joint, rotor, key) that the model or world does not have.
    #[error("{path}: unknown {kind} `{name}`{}{}", if known.is_empty() { String::new() } else { format!(" (known: {})", known.join(", ")) }, did_you_mean(name, known))]
    UnknownName {
        /// The file that uses the name.
        path: PathBuf,
        /// What kind of thing the name was meant to be ("link", "joint", …).
        kind: &'static str,
        /// The name as written.
        name: String,
        /// The names that exist.
        known: Vec<String>,
    },
    /// An override of a world (`--set KEY=VALUE`, or a key of Python's `overrides`) that the
    /// world refuses: the override as the user gave it, and why — never a line of the file it
    /// did not touch.
    #[error("{path}: override `{key}={value}`: {message}")]
    Override {
        /// The world file overridden.
        path: PathBuf,
        /// The dotted key as given.
        key: String,
        /// The value as given.
        value: String,
        /// Why the world refuses it (with a suggestion for a misspelt key).
        message: String,
    },
    /// Cases of a sweep whose world cannot be built, found before its first run: a bad key or
    /// value is one error before any work, not a table of failed rows.
    #[error(
        "{failed} of {total} cases of the sweep cannot be built (no run was started):\n{listing}"
    )]
    SweepCases {
        /// Cases that failed.
        failed: usize,
        /// Cases of the sweep (or shard) checked.
        total: usize,
        /// The first few, a line each (`run N [overrides]: why`).
        listing: String,
    },
    /// The simulation produced a non-finite or out-of-limit state and was stopped.
    #[error("simulation diverged at t = {t_s:.4} s: {body} {quantity} = {value}")]
    Diverged {
        /// Simulation time of the failed step.
        t_s: f64,
        /// The body or rotor at fault.
        body: String,
        /// The quantity that left its range.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// A command given to a running simulation was refused.
    #[error("vehicle `{vehicle}`: {message}")]
    Command {
        /// The vehicle commanded.
        vehicle: String,
        /// Why.
        message: String,
    },
    /// The run was asked to stop (a signal, or [`crate::io::run::RunOptions::stop`]) before its
    /// end; what it had written is kept.
    #[error("stopped at t = {t_s:.4} s before the end of the run (interrupted)")]
    Interrupted {
        /// Simulation time at the stop.
        t_s: f64,
    },
    /// A recording could not be written.
    #[error("recording {path}: {message}")]
    Recording {
        /// The recording file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A vehicle's battery could not go on (its cut-off, or a load beyond what it can give).
    #[error("t = {t_s:.4} s: vehicle `{vehicle}`: {message}")]
    Battery {
        /// Simulation time.
        t_s: f64,
        /// The vehicle.
        vehicle: String,
        /// What happened, with the voltages or powers.
        message: String,
    },
    /// The flight-controller firmware in the loop (Betaflight SITL) could not be found, started,
    /// configured, or stopped answering.
    #[error("t = {t_s:.4} s: vehicle `{vehicle}`: firmware: {message}")]
    Firmware {
        /// Simulation time (negative before the flight: the firmware's boot and configuration).
        t_s: f64,
        /// The vehicle.
        vehicle: String,
        /// What happened, with the port or file.
        message: String,
    },
    /// A batch ([`crate::batch::BatchSim`]) was asked for what it cannot do: no copies, a
    /// wrong number of seeds or rotor commands, a vehicle, observation or copy it does not have.
    #[error("{message}")]
    Batch {
        /// What was asked, and what the batch has.
        message: String,
    },
    /// A copy of a batch could not go on (with [`crate::batch::OnError::Raise`]).
    #[error("{}: {cause}", match copy { Some((i, seed)) => format!("copy {i} (seed {seed})"), None => "packed batch".to_string() })]
    InBatch {
        /// The copy and its seed (`None`: a packed batch, whose copies share one world).
        copy: Option<(usize, u64)>,
        /// The copy's error (in the message, not chained, so it is said once).
        cause: Box<Error>,
    },
    /// No Rerun viewer could be reached to stream to.
    #[error("viewer {url}: {message}")]
    Viewer {
        /// The viewer's gRPC URL.
        url: String,
        /// What failed.
        message: String,
    },
}

/// `; did you mean `x`?` for the known name closest to `name`, when one is close (a typo: at
/// most a third of its characters, and at most 3, edited away); empty otherwise.
pub(crate) fn did_you_mean(name: &str, known: &[String]) -> String {
    let limit = (name.chars().count() / 3).clamp(1, 3);
    known
        .iter()
        .map(|k| (strsim::damerau_levenshtein(name, k), k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map_or_else(String::new, |(_, k)| format!("; did you mean `{k}`?"))
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause: source,
        }
    }

    /// An [`Error::Invalid`] without a known line.
    pub fn invalid(
        path: impl Into<PathBuf>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            path: path.into(),
            line: None,
            field: field.into(),
            message: message.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unknown(name: &str, known: &[&str]) -> String {
        Error::UnknownName {
            path: "w.toml".into(),
            kind: "vehicle",
            name: name.into(),
            known: known.iter().map(|k| k.to_string()).collect(),
        }
        .to_string()
    }

    #[test]
    fn an_unknown_name_suggests_the_closest_known_one() {
        assert_eq!(
            unknown("qaud", &["bench", "quad"]),
            "w.toml: unknown vehicle `qaud` (known: bench, quad); did you mean `quad`?"
        );
        assert_eq!(
            unknown("truck", &["bench", "quad"]),
            "w.toml: unknown vehicle `truck` (known: bench, quad)"
        );
        assert_eq!(unknown("q", &[]), "w.toml: unknown vehicle `q`");
    }
}
