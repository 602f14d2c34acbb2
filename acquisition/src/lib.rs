//! Acquisition: reads the DSP board and the GNSS receiver, decodes and checks every byte,
//! maps board time to host time, and publishes raw samples, GNSS fixes and its health on
//! iceoryx2 (the `ins-acquisition` process, [`process`]). The logic is apart from the I/O:
//! [`pipeline`] takes bytes with receive times, [`link`] is the ports' reopen state machine, [`backlog`] holds back what a
//! port delivers faster than real time after it opens,
//! [`gpsd`] parses gpsd's JSON. `ins-dump` ([`dump`]) shows frames.

pub mod backlog;
pub mod clock;
pub mod dump;
pub mod gnss_fix;
pub mod gpsd;
pub mod link;
pub mod pipeline;
pub mod process;
