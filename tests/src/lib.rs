//! # homeseek-tests
//!
//! Cross-crate integration tests live in `tests/tests/`. The library holds
//! only the determinism probe: built as a `wasm32-unknown-unknown` cdylib and
//! run under Node by `.ci/run`, it must give the same scene fingerprints as
//! the native build (`tests/tests/determinism.rs` holds the golden values).

use homeseek_geometry::procgen::{HomeParams, generate_home};

/// The fingerprint of the default-parameter home with `rooms` rooms for
/// `seed`, or 0 when generation fails. Exported unmangled for the wasm probe.
#[allow(unsafe_code)] // `no_mangle` is the only way to export a plain wasm function
#[unsafe(no_mangle)]
pub extern "C" fn homeseek_home_fingerprint(seed: u64, rooms: u32) -> u64 {
    let params = HomeParams {
        rooms: rooms as usize,
        ..HomeParams::default()
    };
    generate_home(&params, seed).map_or(0, |s| s.fingerprint())
}
