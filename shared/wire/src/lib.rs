//! What the acquisition process, the simulator and the evaluation agree on about bytes:
//! the DSP board's frame format (`docs/protocol.md` version 1) with its encoder and streaming
//! decoder, and the recording format that keeps a drive's raw byte streams for replay.
//!
//! Nothing here does I/O on ports; the decoder takes bytes, the recording reader and writer
//! take any `Read` or `Write`.

pub mod crc;
pub mod decoder;
pub mod frame;
pub mod recording;

pub use decoder::{Decoder, DecoderCounters, Event, MalformedReason, Rejection};
pub use frame::{BoardInfo, Frame, Sample};
