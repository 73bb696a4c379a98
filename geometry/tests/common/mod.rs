//! What the format tests share: a scratch folder that cleans up after itself.

use std::path::{Path, PathBuf};

/// An empty folder `homeseek-{prefix}-{tag}-{pid}` under the system's
/// temporary folder, removed when the test ends (kept when it fails, to
/// look into).
pub fn temp_dir(prefix: &str, tag: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("homeseek-{prefix}-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// A scratch folder: a path, removed on drop unless the thread is
/// panicking (a failing test keeps what it wrote).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
