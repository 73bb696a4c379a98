//! Habitat's dataset layout on disk, in one place:
//! `{root}/{split}/{split}.json.gz` (the split's header: the category maps,
//! or the instruction vocabulary) and `{root}/{split}/content/{scene}.json.gz`
//! (each scene's episodes). `episodes gen`, `demos gen` and `homeseek run`
//! write through it, and `eval`, `replay`, `train` and `demos gen` read
//! through it, so every dataset homeseek writes is one they (and
//! habitat-lab's loaders) read as it is.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use homeseek_tasks::DatasetLimits;

/// A dataset root in Habitat's layout.
#[derive(Clone, Debug)]
pub(crate) struct DatasetLayout {
    root: PathBuf,
}

impl DatasetLayout {
    pub(crate) fn new(root: impl Into<PathBuf>) -> Self {
        DatasetLayout { root: root.into() }
    }

    /// `{root}/{split}/{split}.json.gz`.
    pub(crate) fn split_file(&self, split: &str) -> PathBuf {
        self.root.join(split).join(format!("{split}.json.gz"))
    }

    /// `{root}/{split}/content`.
    pub(crate) fn content_dir(&self, split: &str) -> PathBuf {
        self.root.join(split).join("content")
    }

    /// `{root}/{split}/content/{scene}.json.gz` for a scene's file stem.
    pub(crate) fn content_file(&self, split: &str, scene: &str) -> PathBuf {
        self.content_dir(split).join(format!("{scene}.json.gz"))
    }

    /// Writes the split's header.
    pub(crate) fn write_header(&self, split: &str, bytes: &[u8]) -> Result<PathBuf> {
        let f = self.split_file(split);
        write(&f, bytes)?;
        Ok(f)
    }

    /// Writes one scene's episodes.
    pub(crate) fn write_content(&self, split: &str, scene: &str, bytes: &[u8]) -> Result<PathBuf> {
        let f = self.content_file(split, scene);
        write(&f, bytes)?;
        Ok(f)
    }

    /// The split's content files, sorted (none when it has no content folder).
    pub(crate) fn content_files(&self, split: &str) -> Result<Vec<PathBuf>> {
        let dir = self.content_dir(split);
        if !dir.is_dir() {
            return Ok(Vec::new());
        }
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .with_context(|| format!("reading {}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.to_string_lossy().ends_with(".json.gz"))
            .collect();
        files.sort();
        Ok(files)
    }
}

/// Writes a file, creating its folder.
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Reads a dataset file's bytes, refusing one larger than the default
/// [`DatasetLimits`] before reading it.
pub(crate) fn read_dataset_file(path: &Path) -> Result<Vec<u8>> {
    let what = path.display().to_string();
    let len = std::fs::metadata(path)
        .with_context(|| format!("reading {what}"))?
        .len();
    DatasetLimits::default().check_file_size(len, &what)?;
    std::fs::read(path).with_context(|| format!("reading {what}"))
}
