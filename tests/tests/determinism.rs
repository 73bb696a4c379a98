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
    let got: Vec<(u64, u32, u64)> = GOLDEN
        .iter()
        .map(|&(s, r, _)| (s, r, homeseek_home_fingerprint(s, r)))
        .collect();
    println!("{got:?}");
    assert_eq!(got, GOLDEN.to_vec());
    let json =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/wasm/golden.json")).unwrap();
    for (s, r, f) in GOLDEN {
        assert!(
            json.contains(&format!("[{s}, {r}, \"{f}\"]")),
            "wasm/golden.json lacks {s} {r} {f}"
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
    let got: Vec<(u64, u32, u64)> = PHYSICS_GOLDEN
        .iter()
        .map(|&(s, t, _)| (s, t, homeseek_physics_fingerprint(s, t)))
        .collect();
    println!("{got:?}");
    assert!(
        got.iter().all(|g| g.2 != 0),
        "a scripted sequence failed: {got:?}"
    );
    assert_eq!(got, PHYSICS_GOLDEN.to_vec());
    let json =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/wasm/golden.json")).unwrap();
    for (s, t, h) in PHYSICS_GOLDEN {
        assert!(
            json.contains(&format!("[{s}, {t}, \"{h}\"]")),
            "wasm/golden.json lacks {s} {t} {h}"
        );
    }
}

/// `(seed, episodes, fingerprint)` of `homeseek_objectnav_fingerprint`.
pub const OBJECTNAV_GOLDEN: [(u64, u32, u64); 2] =
    [(1, 2, 11627296776691728895), (5, 2, 12306092730077081148)];

#[test]
fn native_objectnav_matches_the_golden_values() {
    let got: Vec<(u64, u32, u64)> = OBJECTNAV_GOLDEN
        .iter()
        .map(|&(s, n, _)| (s, n, homeseek_objectnav_fingerprint(s, n)))
        .collect();
    println!("{got:?}");
    assert!(got.iter().all(|g| g.2 != 0), "an episode failed: {got:?}");
    assert_eq!(got, OBJECTNAV_GOLDEN.to_vec());
    let json =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/wasm/golden.json")).unwrap();
    for (s, n, h) in OBJECTNAV_GOLDEN {
        assert!(
            json.contains(&format!("[{s}, {n}, \"{h}\"]")),
            "wasm/golden.json lacks {s} {n} {h}"
        );
    }
}
