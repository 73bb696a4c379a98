//! A study's approved demonstrations as a Habitat dataset: the layout
//! `homeseek demos gen` writes (`{split}/{split}.json.gz` and one
//! `content/<scene>.json.gz` per home), each episode with the participant's
//! `reference_replay`, the participant named only by a salted hash.

use std::collections::BTreeMap;

use homeseek_client::{EpisodeSpec, Task};
use homeseek_tasks::{ObjectNavDataset, PickPlaceDataset, TaskConfig};
use sha2::{Digest, Sha256};

use crate::error::CollectError;
use crate::store::Store;

/// An exported study, ready to write.
#[derive(Clone, Debug)]
pub struct Export {
    /// The task.
    pub task: Task,
    /// The split file's bytes (gzip JSON; the category tables, no episodes).
    pub header: Vec<u8>,
    /// `(scene stem, content file bytes)`, one per home, sorted.
    pub content: Vec<(String, Vec<u8>)>,
    /// Demonstrations exported.
    pub episodes: usize,
    /// Distinct participants among them.
    pub participants: usize,
}

/// A participant as an export names them: the first 16 hex digits of
/// SHA-256 over the study's secret salt and their key. Stable within a study
/// (their demonstrations can be grouped), unlinkable to the platform id.
///
/// ```
/// let a = homeseek_collect::anonymise("salt-1", "mturk:A1B2");
/// assert_eq!(a.len(), 16);
/// assert_eq!(a, homeseek_collect::anonymise("salt-1", "mturk:A1B2"));
/// assert_ne!(a, homeseek_collect::anonymise("salt-2", "mturk:A1B2"));
/// ```
pub fn anonymise(salt: &str, participant: &str) -> String {
    let mut h = Sha256::new();
    h.update(salt.as_bytes());
    h.update([0u8]);
    h.update(participant.as_bytes());
    h.finalize()
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn stem(scene_id: &str) -> String {
    let base = scene_id.rsplit('/').next().unwrap_or(scene_id);
    base.rsplit_once('.')
        .map_or(base, |(stem, _)| stem)
        .to_string()
}

impl Store {
    /// The approved demonstrations of `study` as a dataset. A study with
    /// none is an error (an empty dataset trains nothing).
    pub async fn export(&self, study: &str) -> Result<Export, CollectError> {
        let salt = self.study_salt(study).await?;
        let approved = self.approved(study).await?;
        if approved.is_empty() {
            return Err(CollectError::Refused(format!(
                "study {study:?} has no approved demonstrations to export"
            )));
        }
        let task = approved[0].0.header.task;
        let mut people = std::collections::BTreeSet::new();
        let mut by_scene: BTreeMap<String, Vec<(EpisodeSpec, String, String)>> = BTreeMap::new();
        for (rec, participant) in &approved {
            let who = anonymise(&salt, participant);
            people.insert(who.clone());
            by_scene
                .entry(stem(rec.episode.scene_id()))
                .or_default()
                .push((rec.episode.clone(), who, rec.header.recording_id.clone()));
        }
        let tag = |extra: &mut BTreeMap<String, serde_json::Value>, who: &str, rec: &str| {
            extra.insert("homeseek_participant".into(), who.into());
            extra.insert("homeseek_recording".into(), rec.into());
        };
        let categories = &TaskConfig::objectnav().categories;
        let mut content = Vec::new();
        for (scene, demos) in &by_scene {
            let bytes = match task {
                Task::ObjectNav => {
                    let mut d = ObjectNavDataset::with_categories(categories);
                    for (spec, who, rec) in demos {
                        let EpisodeSpec::ObjectNav(e) = spec else {
                            return Err(CollectError::Refused(format!(
                                "study {study:?} mixes tasks"
                            )));
                        };
                        let mut e = e.clone();
                        // Habitat's layout: goals once per category and scene.
                        d.goals_by_category
                            .entry(e.goals_key())
                            .or_insert_with(|| e.goals.clone());
                        e.goals.clear();
                        tag(&mut e.extra, who, rec);
                        d.episodes.push(e);
                    }
                    d.to_json_gz()
                }
                Task::PickPlace => {
                    let mut d = PickPlaceDataset {
                        homeseek_schema: Some(homeseek_tasks::SCHEMA_VERSION),
                        instruction_vocab: serde_json::json!({
                            "sentences": homeseek_tasks::instruction_vocabulary()
                        }),
                        ..PickPlaceDataset::default()
                    };
                    for (spec, who, rec) in demos {
                        let EpisodeSpec::PickPlace(e) = spec else {
                            return Err(CollectError::Refused(format!(
                                "study {study:?} mixes tasks"
                            )));
                        };
                        let mut e = e.clone();
                        tag(&mut e.extra, who, rec);
                        d.episodes.push(e);
                    }
                    d.to_json_gz()
                }
            };
            content.push((scene.clone(), bytes));
        }
        let header = match task {
            Task::ObjectNav => ObjectNavDataset::with_categories(categories).to_json_gz(),
            Task::PickPlace => PickPlaceDataset {
                homeseek_schema: Some(homeseek_tasks::SCHEMA_VERSION),
                ..PickPlaceDataset::default()
            }
            .to_json_gz(),
        };
        Ok(Export {
            task,
            header,
            content,
            episodes: approved.len(),
            participants: people.len(),
        })
    }
}
