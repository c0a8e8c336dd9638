//! What a [`super::BatchSim`] is built with: [`BatchOptions`] (how many copies, their seeds,
//! the commanded vehicle, the observation, substeps, threads, packing) and [`OnError`], the
//! policy for a copy whose run cannot go on.

/// What a batch does when a copy's step fails — a diverging state, a pack at its cut-off, a
/// rotor command refused (a non-finite speed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnError {
    /// [`super::BatchSim::step`] returns the error ([`crate::Error::InBatch`], naming the copy
    /// and its seed). The copy is not marked: the next step tries it again.
    #[default]
    Raise,
    /// The copy is marked failed ([`super::BatchSim::failed`], [`super::BatchSim::error`]) and
    /// left standing — not stepped again — until it is reset; the step goes on for the others.
    /// A packed batch shares one world, so one failure stops every copy.
    Flag,
}

/// How to build a [`super::BatchSim`]: [`BatchOptions::default`] is one copy at the world's
/// seed, the first vehicle, every CSV column, one physics step per step, every core, errors
/// raised, independent copies.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOptions {
    /// Copies (at least 1).
    pub n: usize,
    /// Copy i's seed (`n` of them); `None`: the world's seed + i.
    pub seeds: Option<Vec<u64>>,
    /// The vehicle each copy observes and commands, by name; `None`: the world's first.
    pub vehicle: Option<String>,
    /// The observation, in order: the vehicle's CSV column names and the names of
    /// [`super::DERIVED`]; `None`: every CSV column.
    pub columns: Option<Vec<String>>,
    /// Physics steps per [`super::BatchSim::step`] (at least 1).
    pub substeps: u32,
    /// Threads: independent copies are stepped on a rayon pool of this many, a packed world's
    /// per-vehicle stages on this many (0: every core).
    pub threads: usize,
    /// What a failed copy does.
    pub on_error: OnError,
    /// Whether the copies stand side by side in one rapier world ([`crate::World::packed`]) —
    /// rapier's cost per step shared, one clock, reset all together — instead of each in its
    /// own world. Multirotors only.
    pub packed: bool,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self {
            n: 1,
            seeds: None,
            vehicle: None,
            columns: None,
            substeps: 1,
            threads: 0,
            on_error: OnError::Raise,
            packed: false,
        }
    }
}

impl BatchOptions {
    /// `n` copies, every other option at its default.
    pub fn copies(n: usize) -> Self {
        Self {
            n,
            ..Self::default()
        }
    }
}
