//! What every CLI test needs: run the built `homeseek` and a scratch folder.

use std::path::PathBuf;
use std::process::Command;

/// Runs `homeseek` with `args`: (succeeded, stdout, stderr).
pub fn homeseek(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_homeseek"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// An empty scratch folder unique to this test process and `tag`.
#[allow(dead_code)] // not every test file uses it
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("homeseek-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Whether Debian's Sweet Home 3D catalogues are installed. CI installs
/// them, so there their absence fails the test; elsewhere `what` is
/// reported as skipped.
#[allow(dead_code)] // not every test file uses it
pub fn sweethome3d_installed(what: &str) -> bool {
    let catalogues = homeseek_geometry::formats::sweethome3d::DEFAULT_DIR;
    if std::path::Path::new(catalogues).is_dir() {
        return true;
    }
    assert!(
        std::env::var("CI").is_err(),
        "CI must install sweethome3d-furniture"
    );
    eprintln!("SKIPPED {what}: {catalogues} is missing (apt-get install sweethome3d-furniture)");
    false
}

/// A training config for `homeseek train`: the tiny preset's policy on the
/// demonstrations at `demos` (split `train`) in `scenes`, `epochs` epochs,
/// written to `out`.
#[allow(dead_code)] // not every test file uses it
pub fn tiny_train_config(
    demos: &std::path::Path,
    scenes: &std::path::Path,
    out: &std::path::Path,
    epochs: usize,
) -> String {
    let policy = homeseek_experiment::Preset::Tiny
        .text()
        .split("[policy]")
        .nth(1)
        .unwrap();
    format!(
        "demos = {:?}\nsplit = \"train\"\nscenes = {:?}\nout = {:?}\nepochs = {epochs}\n\n[policy]{policy}",
        demos.to_str().unwrap(),
        scenes.to_str().unwrap(),
        out.to_str().unwrap()
    )
}
