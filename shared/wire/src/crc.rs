//! The two checksums of `docs/protocol.md`: CRC-16/IBM-3740 over the header, CRC-32C over the frame.

use crc::{CRC_16_IBM_3740, CRC_32_ISCSI, Crc, Table};

/// CRC-16/IBM-3740 (CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor).
const HEADER_CRC: Crc<u16> = Crc::<u16>::new(&CRC_16_IBM_3740);

/// CRC-32C (Castagnoli, CRC-32/ISCSI). Slice-by-16 tables: the frame check is the decoder's
/// hot loop, and the 16 KiB table buys about 4× over the byte-wise table.
const FRAME_CRC: Crc<u32, Table<16>> = Crc::<u32, Table<16>>::new(&CRC_32_ISCSI);

/// The header check `hcrc` of a frame: CRC-16/IBM-3740 of `bytes`.
pub fn header_crc(bytes: &[u8]) -> u16 {
    HEADER_CRC.checksum(bytes)
}

/// The frame check `fcrc`, and the recording format's record check: CRC-32C of `bytes`.
pub fn crc32c(bytes: &[u8]) -> u32 {
    FRAME_CRC.checksum(bytes)
}

/// CRC-32C of the concatenation of `parts`, without concatenating them.
pub fn crc32c_of_parts(parts: &[&[u8]]) -> u32 {
    let mut digest = FRAME_CRC.digest();
    for part in parts {
        digest.update(part);
    }
    digest.finalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_values_from_protocol_md() {
        assert_eq!(header_crc(b"123456789"), 0x29B1);
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c_of_parts(&[b"1234", b"", b"56789"]), 0xE306_9283);
    }
}
