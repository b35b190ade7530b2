//! `.gltf` JSON bytes through load → validate → flatten → save (.gltf and .glb) → reload.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Inputs that start with the GLB magic belong to the load_glb target.
    if data.starts_with(b"glTF") {
        return;
    }
    lucent_fuzz::check(data);
});
