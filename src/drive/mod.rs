//! The drive of each rotor: the motor (paper 000 eq. 6) and its ESC speed loop. The sensors
//! that read it (the current sensor, ESC telemetry) live in [`crate::sensors`].

pub mod motor;
