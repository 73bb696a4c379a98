//! A seed makes the same home everywhere. The golden fingerprints below are
//! checked here for the native build, and by `tests/wasm/determinism.mjs`
//! (run by `.ci/run`) for the wasm32 build of the same code.
//!
//! The physics values are the bits of every object pose after a scripted
//! sequence (drops, throws, a grab, a Clarabel-placed release): rapier's
//! `enhanced-determinism` and our fixed iteration orders make them equal.
//!
//! The ObjectNav values hash every pose, measure and RGB, depth and semantic
//! pixel of two demonstrators' episodes in a home: navigation, episode
//! generation, the renderer and the measures, as the browser client runs them.
//!
//! A deliberate change to the generator, the physics, the navmesh, the
//! renderer or a measure changes them: regenerate with
//! `cargo test --release -p homeseek-tests --test determinism -- --nocapture`
//! and copy the printed table here and into `tests/wasm/golden.json`.

use homeseek_tests::{
    homeseek_home_fingerprint, homeseek_objectnav_fingerprint, homeseek_physics_fingerprint,
};

/// `(seed, rooms, fingerprint)`.
pub const GOLDEN: [(u64, u32, u64); 4] = [
    (0, 3, 661908156769443959),
    (1, 6, 1960139735498636708),
    (2, 9, 5624437430857422687),
    (3, 12, 11196512131327597672),
];

#[test]
fn native_fingerprints_match_the_golden_values() {
    let got = native(&GOLDEN, homeseek_home_fingerprint);
    assert_eq!(got, GOLDEN.to_vec());
    in_wasm_golden(&GOLDEN);
}

/// Each golden row's input run natively: `(input, input, value)`, printed
/// for regenerating the tables.
fn native(golden: &[(u64, u32, u64)], f: extern "C" fn(u64, u32) -> u64) -> Vec<(u64, u32, u64)> {
    let got: Vec<_> = golden.iter().map(|&(a, b, _)| (a, b, f(a, b))).collect();
    println!("{got:?}");
    got
}

/// Every golden row is in `tests/wasm/golden.json`, which the wasm probe checks.
fn in_wasm_golden(golden: &[(u64, u32, u64)]) {
    let json =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/wasm/golden.json")).unwrap();
    for (a, b, v) in golden {
        assert!(
            json.contains(&format!("[{a}, {b}, \"{v}\"]")),
            "wasm/golden.json lacks {a} {b} {v}"
        );
    }
}

/// `(seed, ticks, state hash)` of the scripted physics sequence.
pub const PHYSICS_GOLDEN: [(u64, u32, u64); 4] = [
    (0, 40, 10206548953633016261),
    (4, 40, 11291350949158321057),
    (4, 100, 8624579649182187584),
    (7, 60, 14700885650553474701),
];

#[test]
fn native_physics_matches_the_golden_values() {
    let got = native(&PHYSICS_GOLDEN, homeseek_physics_fingerprint);
    assert!(
        got.iter().all(|g| g.2 != 0),
        "a scripted sequence failed: {got:?}"
    );
    assert_eq!(got, PHYSICS_GOLDEN.to_vec());
    in_wasm_golden(&PHYSICS_GOLDEN);
}

/// `(seed, episodes, fingerprint)` of `homeseek_objectnav_fingerprint`.
pub const OBJECTNAV_GOLDEN: [(u64, u32, u64); 2] =
    [(1, 2, 14761077811989904886), (5, 2, 16674663811800487688)];

#[test]
fn native_objectnav_matches_the_golden_values() {
    let got = native(&OBJECTNAV_GOLDEN, homeseek_objectnav_fingerprint);
    assert!(got.iter().all(|g| g.2 != 0), "an episode failed: {got:?}");
    assert_eq!(got, OBJECTNAV_GOLDEN.to_vec());
    in_wasm_golden(&OBJECTNAV_GOLDEN);
}
