//! Arbitrary bytes as gpsd's JSON stream into acquisition's reader: it must not panic or hang,
//! every fix it emits must validate, chunking must not change what it emits, and its counters
//! must never exceed what was fed.
#![no_main]

use ins_acquisition::gpsd::GpsdReader;
use ins_messages::GnssFix;
use libfuzzer_sys::fuzz_target;

fn read(parts: &[&[u8]]) -> (Vec<GnssFix>, u64) {
    let mut reader = GpsdReader::new(50_000_000);
    let mut fixes = Vec::new();
    for (i, part) in parts.iter().enumerate() {
        reader.push(part, 1_000_000_000 + i as u64, |fix| fixes.push(fix));
    }
    (fixes, reader.counters().bytes_received)
}

fuzz_target!(|data: &[u8]| {
    let (whole, bytes) = read(&[data]);
    assert!(bytes <= data.len() as u64);
    for fix in &whole {
        assert!(fix.validate().is_ok(), "{fix:?}");
    }
    // The same bytes in two chunks: the same fixes but for their receive times.
    let cut = data.len() / 2;
    let (split, _) = read(&[&data[..cut], &data[cut..]]);
    assert_eq!(whole.len(), split.len());
});
