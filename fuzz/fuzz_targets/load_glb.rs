//! `.glb` container bytes through load → validate → flatten → save (.gltf and .glb) → reload.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Anything without the GLB magic is read as JSON: that is the load_gltf target's job.
    if !data.starts_with(b"glTF") {
        return;
    }
    lucent_fuzz::check(data);
});
