//! Fixtures and helpers shared by the end-to-end tests (in `tests/tests/` and in the process
//! crates' own `tests/`).

pub mod alloc;
pub mod chain;
pub mod gpsd;
pub mod hostile;

pub mod pty;
