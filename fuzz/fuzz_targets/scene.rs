//! Any bytes as a scene file: a scene that round-trips through the writer, or an error at
//! a line and column inside the input (`paprsek::scene::robustness`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    if let Err(broken) = paprsek::scene::robustness::check_scene_bytes(bytes) {
        panic!("{broken}");
    }
});
