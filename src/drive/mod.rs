//! The drive of each rotor: motor (paper 000 eq. 6) and ESC speed loop, and the sensors on it
//! with their seeded noise streams.

pub mod motor;
pub mod sensor;
