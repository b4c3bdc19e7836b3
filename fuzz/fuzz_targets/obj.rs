//! Any bytes as the OBJ file of a mesh: placed triangles, finite and in range, or an error
//! at a line and column inside the OBJ (`paprsek::scene::robustness`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    if let Err(broken) = paprsek::scene::robustness::check_obj_bytes(bytes) {
        panic!("{broken}");
    }
});
