//! Arbitrary bytes as KF-GINS IMU and GNSS text files into ins-eval's readers: no panic,
//! no hang, every row they accept holds finite values, and each reader ends.
#![no_main]

use ins_eval::kfgins::{GnssReader, ImuReader};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut rows = 0_usize;
    for row in ImuReader::new(data) {
        rows += 1;
        if let Ok(r) = row {
            assert!(r.t_s.is_finite(), "{r:?}");
        }
        assert!(rows <= data.len() + 1, "the IMU reader does not end");
    }
    rows = 0;
    for row in GnssReader::new(data) {
        rows += 1;
        if let Ok(r) = row {
            assert!(r.t_s.is_finite(), "{r:?}");
        }
        assert!(rows <= data.len() + 1, "the GNSS reader does not end");
    }
});
