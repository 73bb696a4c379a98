//! The validation workers: submissions awaiting validation are replayed on
//! blocking threads (the replay is CPU work), several at once, and their
//! verdicts written back.

use std::collections::BTreeMap;
use std::sync::Arc;

use homeseek_client::{AssetHashes, SceneAssets};
use homeseek_tasks::{SceneContext, TaskConfig};
use tokio::task::JoinSet;

use crate::error::CollectError;
use crate::store::{Store, Validation};
use crate::validate::{Report, validate};

/// The scenes a study's episodes use, by scene file name (`home_000007.glb`),
/// with their digests.
#[derive(Clone, Default)]
pub struct Scenes {
    by_name: BTreeMap<String, (Arc<SceneContext>, AssetHashes)>,
    /// The files a page fetches, by scene name (the file's stem).
    assets: BTreeMap<String, Arc<SceneAssets>>,
}

impl Scenes {
    /// No scenes.
    pub fn new() -> Self {
        Scenes::default()
    }

    /// Adds a scene under its file name.
    pub fn insert(&mut self, file_name: impl Into<String>, ctx: SceneContext, hashes: AssetHashes) {
        self.by_name
            .insert(file_name.into(), (Arc::new(ctx), hashes));
    }

    /// Adds a scene from its served files (the server's way: the page
    /// fetches these very bytes, and validation replays on them).
    pub fn insert_assets(
        &mut self,
        assets: SceneAssets,
        config: &TaskConfig,
    ) -> Result<(), CollectError> {
        let ctx = assets.context(config)?;
        let hashes = assets.hashes();
        self.insert(format!("{}.glb", assets.name), ctx, hashes);
        self.assets.insert(assets.name.clone(), Arc::new(assets));
        Ok(())
    }

    /// The served files of the scene a `scene_id` names.
    pub fn assets_for(&self, scene_id: &str) -> Option<&Arc<SceneAssets>> {
        let base = scene_id.rsplit('/').next().unwrap_or(scene_id);
        self.assets
            .get(base.rsplit_once('.').map_or(base, |(stem, _)| stem))
    }

    /// The served files of the scene called `name`.
    pub fn assets(&self, name: &str) -> Option<&Arc<SceneAssets>> {
        self.assets.get(name)
    }

    /// How many scenes.
    pub fn len(&self) -> usize {
        self.by_name.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.by_name.is_empty()
    }

    /// The scene a recording's `scene_id` names (by its last path part).
    pub fn get(&self, scene_id: &str) -> Option<&(Arc<SceneContext>, AssetHashes)> {
        self.by_name
            .get(scene_id.rsplit('/').next().unwrap_or(scene_id))
    }
}

/// Validates up to `limit` pending submissions, `workers` at a time, and
/// stores each verdict; returns the reports in the order they finished.
pub async fn validate_pending(
    store: &Store,
    scenes: &Scenes,
    limit: i64,
    workers: usize,
) -> Result<Vec<Report>, CollectError> {
    let pending = store.pending(limit).await?;
    let mut reports = Vec::with_capacity(pending.len());
    let mut running = JoinSet::new();
    let mut queue = pending.into_iter();
    loop {
        while running.len() < workers.max(1) {
            let Some(rec) = queue.next() else { break };
            let scene = scenes.get(&rec.header.scene_id).cloned();
            running.spawn_blocking(move || match scene {
                Some((ctx, hashes)) => validate(&ctx, &hashes, &rec),
                None => Report {
                    recording_id: rec.header.recording_id.clone(),
                    steps: 0,
                    collection_success: false,
                    habitat_success: 0.0,
                    spl: 0.0,
                    flags: Vec::new(),
                    validation: Validation::Invalid(format!(
                        "scene {} is not one of this study's",
                        rec.header.scene_id
                    )),
                },
            });
        }
        let Some(done) = running.join_next().await else {
            break;
        };
        let report =
            done.map_err(|e| CollectError::Refused(format!("a validation worker failed: {e}")))?;
        store.record_report(&report).await?;
        reports.push(report);
    }
    Ok(reports)
}
