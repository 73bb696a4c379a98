//! A seed makes the same home everywhere. The golden fingerprints below are
//! checked here for the native build, and by `tests/wasm/determinism.mjs`
//! (run by `.ci/run`) for the wasm32 build of the same code.
//!
//! A deliberate change to the generator changes them: regenerate with
//! `cargo test --release -p homeseek-tests --test determinism -- --nocapture`
//! and copy the printed table here and into `tests/wasm/golden.json`.

use homeseek_tests::homeseek_home_fingerprint;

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
