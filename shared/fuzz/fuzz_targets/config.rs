//! Arbitrary text as an installation's configuration: no panic, every error has a message, and
//! a configuration accepted once is accepted again from its own text.
#![no_main]

use ins_config::Config;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Config::from_toml_str(text) {
        Ok(config) => {
            let again = Config::from_toml_str(text).map(|c| c == config);
            assert!(matches!(again, Ok(true)), "not deterministic");
        }
        Err(errors) => assert!(!errors.to_string().is_empty()),
    }
});
