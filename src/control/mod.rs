//! Control: the bench's controllers (paper 000, Fig. 6), the multirotor's cascade with its
//! allocation for any number of rotors, waypoint trajectories, and the Betaflight firmware in
//! the loop.

pub mod bench;
pub mod betaflight;
pub mod multirotor;
pub mod trajectory;
