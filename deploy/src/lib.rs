//! The launcher `ins` and what an installation needs (`deploy/`): the demonstration
//! ([`demo`], [`demo_replay`] for `--speed max`), supervision of the three processes ([`supervisor`]), the configuration check
//! ([`check`]), and the pieces they share: finding the programs ([`binaries`]), child
//! processes stopped cleanly ([`child`]), restart delays ([`backoff`]), what a prefix leaves
//! in shared memory ([`shm`]) and the terminal view ([`view`]).
//!
//! The demonstration needs the simulator's truth and the pose client, so it is the default
//! feature `demo`; the launcher installed on a vehicle is built without it
//! (`--no-default-features`: `install.sh`), and links only what `ins run` and `ins
//! check-config` need.
//!
//! The systemd units, the iceoryx2 configuration, the udev rule and the install script live
//! beside this crate in `deploy/`; `docs/deploy.md` says how to install them.

pub mod backoff;
pub mod binaries;
pub mod check;
pub mod child;
#[cfg(feature = "demo")]
pub mod demo;
pub mod demo_config;
#[cfg(feature = "demo")]
pub mod demo_replay;
pub mod shm;
pub mod supervisor;
#[cfg(feature = "demo")]
pub mod view;
