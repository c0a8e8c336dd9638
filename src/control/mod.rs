//! Control: the bench's controllers (paper 000, Fig. 6), the multirotor's cascade with its
//! allocation for any number of rotors, and waypoint trajectories.

pub mod bench;
pub mod multirotor;
pub mod trajectory;
