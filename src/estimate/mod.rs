//! Estimation from what a vehicle measures: per-rotor heights from the motor currents (paper
//! 000, eqs. 10–16, with RLS), the bench's model-based observer, the multirotor's plane fit,
//! and the offline identification of eq. (14)'s constants.

pub mod current;
pub mod ekf;
pub mod identify;
pub(crate) mod plane_fit;
