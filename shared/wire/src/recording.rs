//! The recording format: a drive's raw byte streams (DSP board and GNSS receiver), exactly as
//! read, each chunk with the host time it was received. Acquisition records and replays it, the
//! simulator writes it, the evaluation reads it. Layout in `docs/recording.md`.
//!
//! ```text
//! file   = header metadata header_crc record*
//! header = magic[8] version:u16 reserved:u16 metadata_len:u32
//!          start_host_time_ns:u64 start_utc_unix_ns:i64              (32 bytes)
//! record = stream:u8 flags:u8 reserved:u16 len:u32 host_time_ns:u64 (16 bytes)
//!          bytes[len] crc:u32
//! ```
//! All little-endian; `header_crc` is CRC-32C of header and metadata, a record's `crc` is
//! CRC-32C of its 16 header bytes and its bytes. A crashed recorder leaves at worst a truncated
//! last record, which the reader reports as such after giving back every complete one.

use std::io::{self, Read, Write};

use crate::crc::crc32c_of_parts;

/// First bytes of every recording. The high first byte and the line feed catch a file that
/// went through a text-mode transfer, as PNG's signature does.
pub const MAGIC: [u8; 8] = *b"\x89INSREC\n";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u16 = 1;
/// Bytes of the fixed file header.
pub const FILE_HEADER_LEN: usize = 32;
/// Bytes of a record header.
pub const RECORD_HEADER_LEN: usize = 16;
/// Longest metadata text, bytes.
pub const MAX_METADATA_LEN: usize = 64 * 1024;
/// Longest chunk a record may hold, bytes; longer writes are split.
pub const MAX_CHUNK_LEN: usize = 1024 * 1024;

/// Which byte stream a chunk belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The DSP board's serial line (`docs/protocol.md` frames).
    Dsp,
    /// The GNSS receiver's serial line (NMEA 0183).
    Gnss,
    /// A stream id this version does not define; readers skip it.
    Other(u8),
}

impl Stream {
    /// The stream's id byte in a record.
    pub fn id(self) -> u8 {
        match self {
            Stream::Dsp => 1,
            Stream::Gnss => 2,
            Stream::Other(id) => id,
        }
    }

    /// The stream of an id byte.
    pub fn from_id(id: u8) -> Self {
        match id {
            1 => Stream::Dsp,
            2 => Stream::Gnss,
            other => Stream::Other(other),
        }
    }
}

/// What the file header says.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RecordingHeader {
    /// Host monotonic clock (CLOCK_MONOTONIC on Linux) when the recording started, ns. Chunk
    /// receive times are on the same clock.
    pub start_host_time_ns: u64,
    /// Wall-clock time at the same instant, ns since the Unix epoch; 0 when unknown.
    pub start_utc_unix_ns: i64,
    /// Free text about the recording (by convention a JSON object: source, configuration,
    /// scenario, seed), at most `MAX_METADATA_LEN` bytes of UTF-8.
    pub metadata: String,
}

/// One chunk of bytes as read from a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Chunk<'a> {
    /// Which port.
    pub stream: Stream,
    /// Host monotonic receive time of the chunk, ns.
    pub host_time_ns: u64,
    /// The bytes, exactly as read.
    pub bytes: &'a [u8],
}

/// What can go wrong reading or writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The underlying reader or writer failed.
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
    /// The file does not start with the recording magic.
    #[error("not a recording (no INSREC signature)")]
    NotARecording,
    /// The file is of a format version this build does not read.
    #[error("recording format version {0} is not supported (this build reads version 1)")]
    UnsupportedVersion(u16),
    /// The header claims more metadata than allowed.
    #[error("metadata of {0} bytes exceeds the {MAX_METADATA_LEN}-byte limit")]
    MetadataTooLong(usize),
    /// The metadata is not UTF-8.
    #[error("metadata is not valid UTF-8")]
    MetadataNotUtf8,
    /// The header's checksum does not match.
    #[error("file header checksum mismatch")]
    HeaderCrc,
    /// The file ended inside the header.
    #[error("file ends inside its header")]
    TruncatedHeader,
    /// A record claims more bytes than allowed: the file is corrupt from here on.
    #[error("record at byte {offset} claims {len} bytes, over the {MAX_CHUNK_LEN}-byte limit")]
    ChunkTooLong {
        /// File offset of the record.
        offset: u64,
        /// Claimed length.
        len: u64,
    },
    /// A record's checksum does not match: the file is corrupt from here on.
    #[error("record at byte {offset} fails its checksum")]
    ChunkCrc {
        /// File offset of the record.
        offset: u64,
    },
    /// The file ends inside a record (the recorder stopped mid-write).
    #[error("file ends inside the record at byte {offset}")]
    TruncatedRecord {
        /// File offset of the record.
        offset: u64,
    },
}

/// Whether `prefix` (the first bytes of a file) starts like a recording.
pub fn is_recording(prefix: &[u8]) -> bool {
    prefix.starts_with(&MAGIC)
}

/// Writes a recording. Buffer the writer (`BufWriter`) and call `flush` at sensible intervals.
pub struct RecordingWriter<W: Write> {
    out: W,
}

impl<W: Write> RecordingWriter<W> {
    /// Writes the file header and returns the writer.
    pub fn new(mut out: W, header: &RecordingHeader) -> Result<Self, RecordingError> {
        let metadata = header.metadata.as_bytes();
        if metadata.len() > MAX_METADATA_LEN {
            return Err(RecordingError::MetadataTooLong(metadata.len()));
        }
        let mut fixed = [0_u8; FILE_HEADER_LEN];
        fixed[0..8].copy_from_slice(&MAGIC);
        fixed[8..10].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
        fixed[12..16].copy_from_slice(&(metadata.len() as u32).to_le_bytes());
        fixed[16..24].copy_from_slice(&header.start_host_time_ns.to_le_bytes());
        fixed[24..32].copy_from_slice(&header.start_utc_unix_ns.to_le_bytes());
        let crc = crc32c_of_parts(&[&fixed, metadata]);
        out.write_all(&fixed)?;
        out.write_all(metadata)?;
        out.write_all(&crc.to_le_bytes())?;
        Ok(Self { out })
    }

    /// Appends the bytes read from `stream` at host time `host_time_ns`, split into records
    /// of at most `MAX_CHUNK_LEN` bytes. An empty chunk writes nothing.
    pub fn write_chunk(
        &mut self,
        stream: Stream,
        host_time_ns: u64,
        bytes: &[u8],
    ) -> Result<(), RecordingError> {
        for part in bytes.chunks(MAX_CHUNK_LEN) {
            let mut head = [0_u8; RECORD_HEADER_LEN];
            head[0] = stream.id();
            head[4..8].copy_from_slice(&(part.len() as u32).to_le_bytes());
            head[8..16].copy_from_slice(&host_time_ns.to_le_bytes());
            let crc = crc32c_of_parts(&[&head, part]);
            self.out.write_all(&head)?;
            self.out.write_all(part)?;
            self.out.write_all(&crc.to_le_bytes())?;
        }
        Ok(())
    }

    /// Flushes the underlying writer.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        Ok(self.out.flush()?)
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(mut self) -> Result<W, RecordingError> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Reads a recording chunk by chunk. Memory is bounded by `MAX_CHUNK_LEN`.
pub struct RecordingReader<R: Read> {
    input: R,
    header: RecordingHeader,
    buf: Vec<u8>,
    /// File offset of the next record.
    offset: u64,
    /// Set once the input is exhausted or corrupt: later calls return `Ok(None)`.
    done: bool,
}

/// Reads until `buf` is full or the input ends; returns the bytes read (fewer than
/// `buf.len()` only at the end of the input).
pub fn read_up_to(input: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match input.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

impl<R: Read> RecordingReader<R> {
    /// Reads and checks the file header.
    pub fn new(mut input: R) -> Result<Self, RecordingError> {
        let mut fixed = [0_u8; FILE_HEADER_LEN];
        let got = read_up_to(&mut input, &mut fixed)?;
        if !is_recording(&fixed[..got]) {
            return Err(RecordingError::NotARecording);
        }
        if got < FILE_HEADER_LEN {
            return Err(RecordingError::TruncatedHeader);
        }
        let version = u16::from_le_bytes([fixed[8], fixed[9]]);
        if version != FORMAT_VERSION {
            return Err(RecordingError::UnsupportedVersion(version));
        }
        let metadata_len = u32::from_le_bytes([fixed[12], fixed[13], fixed[14], fixed[15]]);
        let metadata_len = usize::try_from(metadata_len).unwrap_or(usize::MAX);
        if metadata_len > MAX_METADATA_LEN {
            return Err(RecordingError::MetadataTooLong(metadata_len));
        }
        let mut rest = vec![0_u8; metadata_len + 4];
        if read_up_to(&mut input, &mut rest)? < rest.len() {
            return Err(RecordingError::TruncatedHeader);
        }
        let (metadata, crc) = rest.split_at(metadata_len);
        if crc32c_of_parts(&[&fixed, metadata]).to_le_bytes() != crc {
            return Err(RecordingError::HeaderCrc);
        }
        let metadata =
            String::from_utf8(metadata.to_vec()).map_err(|_| RecordingError::MetadataNotUtf8)?;
        let mut field = [0_u8; 8];
        field.copy_from_slice(&fixed[16..24]);
        let start_host_time_ns = u64::from_le_bytes(field);
        field.copy_from_slice(&fixed[24..32]);
        let start_utc_unix_ns = i64::from_le_bytes(field);
        Ok(Self {
            input,
            header: RecordingHeader {
                start_host_time_ns,
                start_utc_unix_ns,
                metadata,
            },
            buf: Vec::new(),
            offset: (FILE_HEADER_LEN + metadata_len + 4) as u64,
            done: false,
        })
    }

    /// The file header.
    pub fn header(&self) -> &RecordingHeader {
        &self.header
    }

    /// The next chunk, `Ok(None)` at the end of the file. After an error the file cannot be
    /// trusted any further, and every later call returns `Ok(None)`.
    pub fn next_chunk(&mut self) -> Result<Option<Chunk<'_>>, RecordingError> {
        if self.done {
            return Ok(None);
        }
        let result = self.read_record();
        if !matches!(result, Ok(true)) {
            self.done = true;
        }
        match result {
            Ok(true) => {}
            Ok(false) => return Ok(None),
            Err(e) => return Err(e),
        }
        let head = &self.buf[..RECORD_HEADER_LEN];
        let mut time = [0_u8; 8];
        time.copy_from_slice(&head[8..16]);
        Ok(Some(Chunk {
            stream: Stream::from_id(head[0]),
            host_time_ns: u64::from_le_bytes(time),
            bytes: &self.buf[RECORD_HEADER_LEN..self.buf.len() - 4],
        }))
    }

    /// Reads one record into `buf` (header, bytes, crc) and checks it. `Ok(false)` at a clean
    /// end of file.
    fn read_record(&mut self) -> Result<bool, RecordingError> {
        let offset = self.offset;
        let mut head = [0_u8; RECORD_HEADER_LEN];
        match read_up_to(&mut self.input, &mut head)? {
            0 => return Ok(false),
            RECORD_HEADER_LEN => {}
            _ => return Err(RecordingError::TruncatedRecord { offset }),
        }
        let len = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
        let len = usize::try_from(len).unwrap_or(usize::MAX);
        if len > MAX_CHUNK_LEN {
            return Err(RecordingError::ChunkTooLong {
                offset,
                len: len as u64,
            });
        }
        let total = RECORD_HEADER_LEN + len + 4;
        self.buf.clear();
        self.buf.extend_from_slice(&head);
        self.buf.resize(total, 0);
        if read_up_to(&mut self.input, &mut self.buf[RECORD_HEADER_LEN..])? < len + 4 {
            return Err(RecordingError::TruncatedRecord { offset });
        }
        let (body, crc) = self.buf.split_at(total - 4);
        if crc32c_of_parts(&[body]).to_le_bytes() != crc {
            return Err(RecordingError::ChunkCrc { offset });
        }
        self.offset += total as u64;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_recording() -> Vec<u8> {
        let header = RecordingHeader {
            start_host_time_ns: 5_000,
            start_utc_unix_ns: 1_765_000_000_000_000_000,
            metadata: r#"{"source":"test"}"#.into(),
        };
        let mut w = RecordingWriter::new(Vec::new(), &header).unwrap();
        w.write_chunk(Stream::Dsp, 5_100, &[0xA5, 0x5A, 1]).unwrap();
        w.write_chunk(Stream::Gnss, 5_200, b"$GPGGA,...\r\n")
            .unwrap();
        w.write_chunk(Stream::Other(9), 5_300, b"future").unwrap();
        w.write_chunk(Stream::Dsp, 5_400, &[]).unwrap();
        w.into_inner().unwrap()
    }

    #[test]
    fn round_trips_header_and_chunks() {
        let bytes = sample_recording();
        let mut r = RecordingReader::new(bytes.as_slice()).unwrap();
        assert_eq!(r.header().start_host_time_ns, 5_000);
        assert_eq!(r.header().start_utc_unix_ns, 1_765_000_000_000_000_000);
        assert_eq!(r.header().metadata, r#"{"source":"test"}"#);
        let c = r.next_chunk().unwrap().unwrap();
        assert_eq!(
            (c.stream, c.host_time_ns, c.bytes),
            (Stream::Dsp, 5_100, &[0xA5, 0x5A, 1][..])
        );
        let c = r.next_chunk().unwrap().unwrap();
        assert_eq!((c.stream, c.bytes), (Stream::Gnss, &b"$GPGGA,...\r\n"[..]));
        let c = r.next_chunk().unwrap().unwrap();
        assert_eq!(c.stream, Stream::Other(9));
        assert!(r.next_chunk().unwrap().is_none());
        assert!(r.next_chunk().unwrap().is_none());
    }

    #[test]
    fn layout_is_as_documented() {
        let bytes = sample_recording();
        assert_eq!(&bytes[..8], b"\x89INSREC\n");
        assert_eq!(&bytes[8..10], &[1, 0]);
        let meta_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        assert_eq!(meta_len, 17);
        let first = FILE_HEADER_LEN + meta_len + 4;
        assert_eq!(bytes[first], 1, "stream id of the DSP board");
        assert_eq!(&bytes[first + 4..first + 8], &[3, 0, 0, 0]);
        assert_eq!(
            u64::from_le_bytes(bytes[first + 8..first + 16].try_into().unwrap()),
            5_100
        );
    }

    #[test]
    fn truncated_tail_gives_back_complete_records_first() {
        let bytes = sample_recording();
        let cut = &bytes[..bytes.len() - 3];
        let mut r = RecordingReader::new(cut).unwrap();
        assert!(r.next_chunk().unwrap().is_some());
        assert!(r.next_chunk().unwrap().is_some());
        assert!(matches!(
            r.next_chunk(),
            Err(RecordingError::TruncatedRecord { .. })
        ));
        assert!(r.next_chunk().unwrap().is_none());
    }

    #[test]
    fn corruption_is_detected() {
        let mut bytes = sample_recording();
        let last = bytes.len() - 6;
        bytes[last] ^= 0x01;
        let mut r = RecordingReader::new(bytes.as_slice()).unwrap();
        r.next_chunk().unwrap();
        r.next_chunk().unwrap();
        assert!(matches!(
            r.next_chunk(),
            Err(RecordingError::ChunkCrc { .. })
        ));

        let mut bytes = sample_recording();
        bytes[20] ^= 0x01;
        assert!(matches!(
            RecordingReader::new(bytes.as_slice()),
            Err(RecordingError::HeaderCrc)
        ));
        let mut bytes = sample_recording();
        bytes[8] = 2;
        assert!(matches!(
            RecordingReader::new(bytes.as_slice()),
            Err(RecordingError::UnsupportedVersion(2))
        ));
        assert!(matches!(
            RecordingReader::new(&b"\xa5\x5a\x01"[..]),
            Err(RecordingError::NotARecording)
        ));
        assert!(matches!(
            RecordingReader::new(&MAGIC[..]),
            Err(RecordingError::TruncatedHeader)
        ));
    }

    #[test]
    fn absurd_lengths_are_refused_without_allocating_them() {
        let mut bytes = sample_recording();
        let first = FILE_HEADER_LEN + 17 + 4;
        bytes[first + 4..first + 8].copy_from_slice(&u32::MAX.to_le_bytes());
        let mut r = RecordingReader::new(bytes.as_slice()).unwrap();
        assert!(matches!(
            r.next_chunk(),
            Err(RecordingError::ChunkTooLong { .. })
        ));
        let mut bytes = sample_recording();
        bytes[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            RecordingReader::new(bytes.as_slice()),
            Err(RecordingError::MetadataTooLong(_))
        ));
    }

    #[test]
    fn long_chunks_are_split() {
        let big = vec![7_u8; MAX_CHUNK_LEN + 10];
        let mut w = RecordingWriter::new(Vec::new(), &RecordingHeader::default()).unwrap();
        w.write_chunk(Stream::Dsp, 1, &big).unwrap();
        let bytes = w.into_inner().unwrap();
        let mut r = RecordingReader::new(bytes.as_slice()).unwrap();
        assert_eq!(r.next_chunk().unwrap().unwrap().bytes.len(), MAX_CHUNK_LEN);
        assert_eq!(r.next_chunk().unwrap().unwrap().bytes.len(), 10);
        assert!(r.next_chunk().unwrap().is_none());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(128))]

        /// Whatever is written is read back, chunk for chunk.
        #[test]
        fn round_trips_any_chunks(
            chunks in proptest::collection::vec(
                (0_u8..4, proptest::prelude::any::<u64>(), proptest::collection::vec(proptest::prelude::any::<u8>(), 1..300)),
                0..20,
            ),
            metadata in ".{0,100}",
        ) {
            let header = RecordingHeader { start_host_time_ns: 1, start_utc_unix_ns: -1, metadata };
            let mut w = RecordingWriter::new(Vec::new(), &header).unwrap();
            for (stream, t, bytes) in &chunks {
                w.write_chunk(Stream::from_id(*stream), *t, bytes).unwrap();
            }
            let file = w.into_inner().unwrap();
            let mut r = RecordingReader::new(file.as_slice()).unwrap();
            proptest::prop_assert_eq!(r.header(), &header);
            for (stream, t, bytes) in &chunks {
                let c = r.next_chunk().unwrap().unwrap();
                proptest::prop_assert_eq!((c.stream, c.host_time_ns, c.bytes), (Stream::from_id(*stream), *t, bytes.as_slice()));
            }
            proptest::prop_assert!(r.next_chunk().unwrap().is_none());
        }

        /// Random bytes after a valid header, or flipped bits anywhere: errors, never panics,
        /// and never more bytes out than went in.
        #[test]
        fn hostile_files_give_errors_not_panics(
            tail in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..2000),
            flip in proptest::prelude::any::<(usize, u8)>(),
        ) {
            let mut file = sample_recording();
            file.extend(&tail);
            let at = flip.0 % file.len();
            file[at] ^= flip.1;
            if let Ok(mut r) = RecordingReader::new(file.as_slice()) {
                let mut total = 0;
                while let Ok(Some(c)) = r.next_chunk() {
                    total += c.bytes.len();
                }
                proptest::prop_assert!(total <= file.len());
            }
        }
    }
}
