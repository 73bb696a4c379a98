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

/// An empty scratch folder unique to this test process and `tag`, removed
/// when the test ends (kept when it fails, to look into).
#[allow(dead_code)] // not every test file uses it
pub fn temp_dir(tag: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("homeseek-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    Scratch(d)
}

/// A scratch folder: a path, removed on drop unless the thread is
/// panicking (a failing test keeps what it wrote).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for Scratch {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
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
