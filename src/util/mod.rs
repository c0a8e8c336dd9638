//! Small pieces every layer shares and none owns: the hash of names, the seeded noise streams,
//! TOML reading with file:line:column errors, and single-value checks. It imports nothing of the
//! crate but [`crate::error`].

pub(crate) mod check;
pub(crate) mod hash;
pub(crate) mod path;
pub(crate) mod rng;
pub(crate) mod toml;
