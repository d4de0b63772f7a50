//! Any bytes given to the controller's state decoder are refused with an error,
//! or decode to a state whose encoding (in the current format) decodes and
//! re-encodes to itself, and which steps without a panic (the FMU's
//! fmi2DeSerializeFMUstate decodes through this path).
#![no_main]

use libfuzzer_sys::fuzz_target;
use quadruped_cpg::Controller;

fuzz_target!(|data: &[u8]| {
    if let Ok(mut c) = Controller::decode(data) {
        let bytes = c.encode();
        let again = Controller::decode(&bytes).expect("a state's own encoding decodes");
        assert_eq!(again.encode(), bytes, "the encoding is stable");
        let _ = c.step(1e-3);
        let _ = c.outputs();
    }
});
