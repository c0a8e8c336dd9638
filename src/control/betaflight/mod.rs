//! A real flight controller in the loop: Betaflight's SITL firmware, built from source with
//! dronecoil's lockstep patch (`scripts/betaflight/`), flies a quadrotor. [`packet`] holds the
//! UDP packets and the frame conventions derived from the firmware's `sitl.c`; [`link`] the
//! process, its ports, the lockstep exchange, MSP and the CLI; [`pilot`] the RC sticks (a
//! schedule, or a pilot flying positions in angle mode); [`session`] a firmware's whole life —
//! configured over its CLI, restarted, flown one gyro cycle per exchange. The vehicle's
//! component that uses them is `sim::vehicle::multirotor::firmware`.

pub mod link;
pub mod packet;
pub mod pilot;
pub mod session;
pub mod spec;
