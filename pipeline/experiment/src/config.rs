//! What an experiment generates, trains and evaluates: [`ExperimentConfig`]
//! and the presets shipped with the crate.

use homeseek_geometry::MP3D_OBJECTNAV;
use homeseek_learn::{PolicyConfig, TrainerConfig};
use homeseek_tasks::TaskConfig;
use serde::{Deserialize, Serialize};

use crate::error::{ExperimentError, Result};

/// An experiment: training and unseen validation homes, ObjectNav
/// episodes, explorer and shortest-path demonstrations matched in total
/// steps, one policy imitating each, evaluation next to the demonstrators.
///
/// ```
/// use homeseek_experiment::{ExperimentConfig, Preset};
///
/// let c = ExperimentConfig::preset(Preset::Quick);
/// assert_eq!(c.name, "quick");
/// // A config round-trips through its TOML form.
/// let again = ExperimentConfig::from_toml(&c.to_toml()?, "quick.toml")?;
/// assert_eq!(again.train_homes, c.train_homes);
/// # Ok::<(), homeseek_experiment::ExperimentError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentConfig {
    /// Run name (the folder under `runs/`).
    pub name: String,
    /// The task: ObjectNav (the default, left out of the TOML) or
    /// Pick-and-Place ([`crate::run_pickplace`]).
    #[serde(default, skip_serializing_if = "Task::is_objectnav")]
    pub task: Task,
    /// Training homes.
    pub train_homes: u64,
    /// Seed of the first training home.
    pub train_seed: u64,
    /// Unseen validation homes.
    pub val_homes: u64,
    /// Seed of the first validation home (far from the training seeds).
    pub val_seed: u64,
    /// Rooms per home, `lo-hi` (per storey).
    pub rooms: String,
    /// Storeys per home, 1 to 3 (joined by flights of stairs; 3 storeys
    /// take at most 10 rooms each). The imitable explorer is calibrated to
    /// the paper's people on one storey only.
    #[serde(default = "one_storey", skip_serializing_if = "is_one_storey")]
    pub storeys: usize,
    /// Explorer demonstrations per training home.
    pub demos_per_home: usize,
    /// Validation episodes per home.
    pub val_episodes_per_home: usize,
    /// Camera resolution (square) the policies see.
    pub image_size: usize,
    /// Training epochs per policy.
    pub epochs: usize,
    /// The policy.
    pub policy: PolicyConfig,
    /// The trainer.
    pub trainer: TrainerConfig,
    /// Sample actions (true) or act greedily (false) in evaluation.
    pub sample_actions: bool,
    /// Checkpoint selection: every `select_every` epochs each policy is
    /// evaluated on the episodes of `select_homes` further unseen homes
    /// (neither trained on nor used in the final evaluation), and the best
    /// checkpoint (success, then SPL) is the one evaluated and saved. 0
    /// keeps the last epoch's.
    #[serde(default)]
    pub select_every: usize,
    /// Homes of the selection subset.
    #[serde(default)]
    pub select_homes: u64,
    /// Selection episodes per home.
    #[serde(default = "default_select_episodes")]
    pub select_episodes_per_home: usize,
    /// Seed of the first selection home.
    #[serde(default = "default_select_seed")]
    pub select_seed: u64,
    /// Dataset-size sweep: fractions in (0, 1) of the explorer
    /// demonstrations (the first of each home) to train on as well, each
    /// against shortest paths matched in steps; both imitators of every
    /// size are evaluated on the unseen homes. Empty: no sweep.
    #[serde(default)]
    pub sweep: Vec<f64>,
    /// Training seeds: each imitator is trained once per seed (its initial
    /// weights and data order: the trainer's `seed` set to it) and every
    /// one is evaluated on the same unseen episodes; the table's imitator
    /// rows and the paired statistics average over them. Empty: the
    /// trainer's seed alone. The first seed's imitators are the ones saved
    /// under `checkpoints/`, swept and drawn.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<u64>,
    /// Also evaluate the imitators acting the other way (sampling when
    /// `sample_actions` is false, greedily when it is true), every seed on
    /// the same episodes: the report's secondary rows.
    #[serde(default, skip_serializing_if = "is_false")]
    pub secondary_mode: bool,
    /// Rules every split's ObjectNav episodes must pass beyond the
    /// generator's (none by default).
    #[serde(default, skip_serializing_if = "EpisodeFilter::is_none")]
    pub episode_filter: EpisodeFilter,
    /// Keep only the explorer's successful demonstrations (as people's
    /// failed attempts are not in the paper's dataset): each home's
    /// episodes are demonstrated in order until `demos_per_home` succeed.
    #[serde(default, skip_serializing_if = "is_false")]
    pub successful_demos_only: bool,
    /// The human-like demonstrator: the explorer that plans over the whole
    /// navmesh (`map`, the default) or the one that knows only what it has
    /// observed (`imitable`, [`homeseek_tasks::ImitableExplorer`]).
    #[serde(default, skip_serializing_if = "ExplorerKind::is_map")]
    pub explorer: ExplorerKind,
    /// What the homes are furnished with: the generator's own shapes
    /// (`builtin`, the default), real models from Sweet Home 3D
    /// catalogues (`sweethome3d`, Debian's `sweethome3d-furniture`), or
    /// only those of their models that are mostly textured
    /// (`sweethome3d-textured`).
    #[serde(default, skip_serializing_if = "Furniture::is_builtin")]
    pub furniture: Furniture,
    /// The folder of `.sh3f` catalogues the Sweet Home 3D choices read (default
    /// `/usr/share/sweethome3d/furniture`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub furniture_dir: Option<std::path::PathBuf>,
}

/// What procedural homes are furnished with.
///
/// ```
/// use homeseek_experiment::Furniture;
/// assert_eq!(Furniture::default(), Furniture::Builtin);
/// assert_eq!(Furniture::Sweethome3d.label(), "Sweet Home 3D models");
/// let f: Furniture = serde_json::from_str("\"sweethome3d-textured\"").unwrap();
/// assert_eq!(f, Furniture::Sweethome3dTextured);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Furniture {
    /// The generator's primitive shapes: embedded, nothing to install.
    #[default]
    Builtin,
    /// Real models from the Sweet Home 3D catalogues, where one fits the
    /// piece the room priors drew.
    Sweethome3d,
    /// The Sweet Home 3D models of which at least half the triangles are
    /// textured ([`TEXTURED_SHARE`]): fewer models, most surfaces
    /// photographs, as in a scanned home.
    #[serde(rename = "sweethome3d-textured")]
    Sweethome3dTextured,
}

/// The share of a model's triangles that must be textured for
/// [`Furniture::Sweethome3dTextured`] to use it.
pub const TEXTURED_SHARE: f32 = homeseek_geometry::procgen::library::MOSTLY_TEXTURED;

impl Furniture {
    /// Whether it is the default (left out when written).
    pub fn is_builtin(&self) -> bool {
        *self == Furniture::Builtin
    }

    /// Its name in prose.
    pub fn label(self) -> &'static str {
        match self {
            Furniture::Builtin => "built-in shapes",
            Furniture::Sweethome3d => "Sweet Home 3D models",
            Furniture::Sweethome3dTextured => "textured Sweet Home 3D models",
        }
    }
}

/// Which human-like ObjectNav demonstrator a run uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExplorerKind {
    /// [`homeseek_tasks::Explorer`]: frontiers and geodesics over the
    /// whole navmesh.
    #[default]
    Map,
    /// [`homeseek_tasks::ImitableExplorer`]: only what it has observed.
    Imitable,
}

impl ExplorerKind {
    /// Whether it is the default (left out when written).
    pub fn is_map(&self) -> bool {
        *self == ExplorerKind::Map
    }
}

/// Rules an episode must pass beyond the generator's, so that episodes
/// need search: measured by [`homeseek_tasks::Difficulty`].
///
/// ```
/// use homeseek_experiment::EpisodeFilter;
/// let f = EpisodeFilter { min_geodesic: 4.0, search_only: true };
/// assert!(!f.is_none());
/// assert_eq!(f.describe(), "a geodesic of at least 4 m, no goal in sight from the start");
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeFilter {
    /// The shortest start-to-goal geodesic, metres (0: the generator's 1 m).
    #[serde(default)]
    pub min_geodesic: f32,
    /// Drop episodes whose start sees a goal on a full turn.
    #[serde(default)]
    pub search_only: bool,
}

impl EpisodeFilter {
    /// Whether it lets every episode through.
    pub fn is_none(&self) -> bool {
        self.min_geodesic <= 0.0 && !self.search_only
    }

    /// Whether an episode of this difficulty passes.
    pub fn passes(&self, d: &homeseek_tasks::Difficulty) -> bool {
        d.geodesic_distance >= self.min_geodesic && !(self.search_only && d.visible_from_start)
    }

    /// The rules in words.
    pub fn describe(&self) -> String {
        let mut rules = Vec::new();
        if self.min_geodesic > 0.0 {
            rules.push(format!("a geodesic of at least {} m", self.min_geodesic));
        }
        if self.search_only {
            rules.push("no goal in sight from the start".to_string());
        }
        rules.join(", ")
    }
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn default_select_episodes() -> usize {
    4
}

fn default_select_seed() -> u64 {
    50_000
}

/// The task an experiment studies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// ObjectNav ("find a chair"): [`crate::run`].
    #[default]
    ObjectNav,
    /// Pick-and-Place ("place the mug on the counter"): [`crate::run_pickplace`].
    PickPlace,
}

impl Task {
    /// Its name in prose.
    ///
    /// ```
    /// assert_eq!(homeseek_experiment::Task::PickPlace.label(), "Pick-and-Place");
    /// ```
    pub fn label(self) -> &'static str {
        match self {
            Task::ObjectNav => "ObjectNav",
            Task::PickPlace => "Pick-and-Place",
        }
    }

    /// Whether it is ObjectNav (the TOML's default, left out when written).
    pub fn is_objectnav(&self) -> bool {
        *self == Task::ObjectNav
    }
}

/// The experiments shipped in `pipeline/experiment/presets/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// A smoke test of every stage in seconds (its numbers mean nothing).
    Tiny,
    /// A small study that finishes in about two minutes on two cores.
    Quick,
    /// The quick model on more data, with a dataset-size sweep (under a
    /// quarter of an hour on two cores).
    Medium,
    /// More homes and demonstrations, 64×64 inputs, a 512-unit GRU and a
    /// sweep (about half an hour on two cores, 8 GB of memory).
    Full,
    /// The paper's protocol at pilot size: larger homes, episodes that
    /// need search, three training seeds, greedy and sampled evaluation,
    /// BPTT over 128 steps with a decayed learning rate, the paired
    /// statistics (under half an hour on two cores).
    Pilot,
    /// The pilot's protocol and model on 3.3 times its demonstrations and
    /// 3 times its unseen episodes (10 unseen homes, enough for the
    /// bootstrap to decide).
    Paper,
    /// The quick study on homes furnished with real Sweet Home 3D models
    /// (`apt-get install sweethome3d-furniture`).
    Furnished,
}

impl Preset {
    /// Every preset, smallest first.
    pub const ALL: [Preset; 7] = [
        Preset::Tiny,
        Preset::Quick,
        Preset::Furnished,
        Preset::Medium,
        Preset::Full,
        Preset::Pilot,
        Preset::Paper,
    ];

    /// The preset's TOML text.
    pub const fn text(self) -> &'static str {
        match self {
            Preset::Tiny => include_str!("../presets/tiny.toml"),
            Preset::Quick => include_str!("../presets/quick.toml"),
            Preset::Medium => include_str!("../presets/medium.toml"),
            Preset::Full => include_str!("../presets/full.toml"),
            Preset::Pilot => include_str!("../presets/pilot.toml"),
            Preset::Paper => include_str!("../presets/paper.toml"),
            Preset::Furnished => include_str!("../presets/furnished.toml"),
        }
    }

    /// The preset's TOML text for a task; Pick-and-Place has no medium one.
    pub const fn text_for(self, task: Task) -> Option<&'static str> {
        match (task, self) {
            (Task::ObjectNav, p) => Some(p.text()),
            (Task::PickPlace, Preset::Tiny) => Some(include_str!("../presets/pickplace_tiny.toml")),
            (Task::PickPlace, Preset::Quick) => {
                Some(include_str!("../presets/pickplace_quick.toml"))
            }
            (Task::PickPlace, Preset::Full) => Some(include_str!("../presets/pickplace_full.toml")),
            (
                Task::PickPlace,
                Preset::Medium | Preset::Pilot | Preset::Paper | Preset::Furnished,
            ) => None,
        }
    }
}

fn one_storey() -> usize {
    1
}

fn is_one_storey(storeys: &usize) -> bool {
    *storeys == 1
}

impl ExperimentConfig {
    /// A shipped preset (validated when this crate is tested).
    pub fn preset(p: Preset) -> ExperimentConfig {
        ExperimentConfig::from_toml(p.text(), "the embedded preset")
            .expect("the shipped presets are valid")
    }

    /// A shipped preset of a task, `None` where the task has none of that
    /// size.
    ///
    /// ```
    /// use homeseek_experiment::{ExperimentConfig, Preset, Task};
    /// let c = ExperimentConfig::preset_for(Task::PickPlace, Preset::Quick).unwrap();
    /// assert_eq!((c.task, c.name.as_str()), (Task::PickPlace, "pickplace_quick"));
    /// assert!(ExperimentConfig::preset_for(Task::PickPlace, Preset::Medium).is_none());
    /// ```
    pub fn preset_for(task: Task, p: Preset) -> Option<ExperimentConfig> {
        p.text_for(task).map(|text| {
            ExperimentConfig::from_toml(text, "the embedded preset")
                .expect("the shipped presets are valid")
        })
    }

    /// Parses and validates a config; errors name `what` (the file).
    pub fn from_toml(text: &str, what: &str) -> Result<ExperimentConfig> {
        let c: ExperimentConfig = toml::from_str(text).map_err(|e| ExperimentError::Config {
            what: what.to_string(),
            problem: format!("not a valid experiment config: {e}"),
        })?;
        c.validate(what)?;
        Ok(c)
    }

    /// The config as TOML (what a run folder's `config.toml` holds).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| ExperimentError::Config {
            what: self.name.clone(),
            problem: format!("cannot be written as TOML: {e}"),
        })
    }

    /// Checks everything a run relies on before anything is generated.
    pub fn validate(&self, what: &str) -> Result<()> {
        let bad = |problem: String| ExperimentError::Config {
            what: what.to_string(),
            problem,
        };
        self.policy
            .validate()
            .map_err(|e| bad(format!("policy: {e}")))?;
        homeseek_learn::Trainer::new(self.trainer.clone())
            .map_err(|e| bad(format!("trainer: {e}")))?;
        if self.train_homes == 0
            || self.val_homes == 0
            || self.demos_per_home == 0
            || self.epochs == 0
        {
            return Err(bad(
                "train_homes, val_homes, demos_per_home and epochs must be positive".into(),
            ));
        }
        if self.image_size < 8 || self.image_size > 256 {
            return Err(bad(format!(
                "image_size must be 8 to 256, got {}",
                self.image_size
            )));
        }
        if let Some(f) = self.sweep.iter().find(|f| !(**f > 0.0 && **f < 1.0)) {
            return Err(bad(format!("sweep fractions must lie in (0, 1), got {f}")));
        }
        let mut seeds = self.seeds.clone();
        seeds.sort_unstable();
        if seeds.windows(2).any(|w| w[0] == w[1]) {
            return Err(bad(format!("seeds {:?} repeat a seed", self.seeds)));
        }
        let f = &self.episode_filter;
        if !(f.min_geodesic.is_finite() && (0.0..=30.0).contains(&f.min_geodesic)) {
            return Err(bad(format!(
                "episode_filter.min_geodesic must be 0 to 30 m, got {}",
                f.min_geodesic
            )));
        }
        let (_, most) = self.room_range().map_err(&bad)?;
        homeseek_geometry::procgen::HomeParams {
            rooms: most,
            storeys: self.storeys,
            ..Default::default()
        }
        .validate()
        .map_err(|e| bad(e.to_string()))?;
        if self.name.is_empty() || self.name.contains(['/', '\\']) || self.name.starts_with('.') {
            return Err(bad(format!(
                "name {:?} must be a plain folder name",
                self.name
            )));
        }
        Ok(())
    }

    /// `rooms` as an inclusive range.
    pub fn room_range(&self) -> core::result::Result<(usize, usize), String> {
        let spec = &self.rooms;
        let (a, b) = spec.split_once('-').unwrap_or((spec, spec));
        let parse = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| format!("rooms {spec:?} must be `lo-hi`"))
        };
        let (a, b) = (parse(a)?, parse(b)?);
        if a > b || a < 3 || b > 12 {
            return Err(format!("rooms {spec:?} must lie in 3-12"));
        }
        Ok((a, b))
    }

    /// The policy as the experiment builds it: the config's, at the
    /// camera's resolution, with ObjectNav's six actions and 21 goals, or
    /// Pick-and-Place's nine actions, the instruction vocabulary and no goal
    /// category or goal mask.
    pub fn policy_config(&self) -> PolicyConfig {
        let mut p = self.policy.clone();
        p.image_size = [self.image_size, self.image_size];
        match self.task {
            Task::ObjectNav => {
                p.actions = 6;
                p.goal_categories = MP3D_OBJECTNAV.entries.len();
            }
            Task::PickPlace => {
                p.actions = 9;
                p.goal_categories = 0;
                p.semantic_mask = false;
                p.instruction_vocab = homeseek_tasks::instruction_vocabulary().len();
                if p.instruction_hidden == 0 {
                    p.instruction_hidden = 64;
                }
            }
        }
        p
    }

    /// The task the policies see at the policy's resolution: ObjectNav with
    /// RGB, depth and semantics, or Pick-and-Place with RGB and depth.
    pub fn task_config(&self) -> TaskConfig {
        let (w, h) = (self.image_size as u32, self.image_size as u32);
        match self.task {
            Task::ObjectNav => {
                let mut t = TaskConfig::objectnav().with_resolution(w, h);
                t.sensor.semantic = true;
                t
            }
            Task::PickPlace => TaskConfig::pickplace().with_resolution(w, h),
        }
    }

    /// The same task without the behaviour metrics (coverage, peeks,
    /// panoramic turns, beelines): rendering demonstrations and choosing
    /// checkpoints read only Habitat's measures, and the two fogs of war
    /// are most of a step's cost without sensors.
    ///
    /// ```
    /// use homeseek_experiment::{ExperimentConfig, Preset};
    /// let c = ExperimentConfig::preset(Preset::Quick);
    /// assert!(c.task_config().behaviour_metrics && !c.lean_task_config().behaviour_metrics);
    /// ```
    pub fn lean_task_config(&self) -> TaskConfig {
        let mut t = self.task_config();
        t.behaviour_metrics = false;
        t
    }

    /// The same task without sensors: what the demonstrators need.
    pub fn blind_task_config(&self) -> TaskConfig {
        let mut t = self.task_config();
        t.sensor.rgb = false;
        t.sensor.depth = false;
        t.sensor.semantic = false;
        t
    }

    /// The training seeds, the first being the one whose imitators are
    /// saved: `seeds`, or the trainer's seed alone.
    ///
    /// ```
    /// use homeseek_experiment::{ExperimentConfig, Preset};
    /// let mut c = ExperimentConfig::preset(Preset::Quick);
    /// assert_eq!(c.training_seeds(), vec![c.trainer.seed]);
    /// c.seeds = vec![5, 6];
    /// assert_eq!(c.training_seeds(), vec![5, 6]);
    /// assert_eq!(c.with_seed(6).trainer.seed, 6);
    /// ```
    pub fn training_seeds(&self) -> Vec<u64> {
        if self.seeds.is_empty() {
            vec![self.trainer.seed]
        } else {
            self.seeds.clone()
        }
    }

    /// The config with the trainer's seed set to `seed`.
    pub fn with_seed(&self, seed: u64) -> ExperimentConfig {
        let mut c = self.clone();
        c.trainer.seed = seed;
        c
    }

    /// The config of the blind imitator, a difficulty baseline: the same
    /// policy and training without RGB, depth or goal mask.
    pub fn blind_imitator_config(&self) -> ExperimentConfig {
        let mut c = self.clone();
        c.policy.rgb = false;
        c.policy.depth = false;
        c.policy.semantic_mask = false;
        c
    }

    /// The config acting the other way in evaluation (the secondary mode).
    pub fn other_mode(&self) -> ExperimentConfig {
        let mut c = self.clone();
        c.sample_actions = !c.sample_actions;
        c
    }

    /// Whether checkpoints are selected on further unseen homes.
    pub fn selects(&self) -> bool {
        self.select_every > 0 && self.select_homes > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid() {
        for p in Preset::ALL {
            let c = ExperimentConfig::from_toml(p.text(), "preset").unwrap();
            assert!(c.train_homes > 0);
            assert_eq!(c.task, Task::ObjectNav);
            // ObjectNav configs never mention the task (run folders stay as they were).
            assert!(!c.to_toml().unwrap().contains("task"));
            if let Some(text) = p.text_for(Task::PickPlace) {
                let c = ExperimentConfig::from_toml(text, "preset").unwrap();
                assert_eq!(c.task, Task::PickPlace);
                assert_eq!(c.policy_config().actions, 9);
                let again = ExperimentConfig::from_toml(&c.to_toml().unwrap(), "again").unwrap();
                assert_eq!(again, c);
            }
        }
    }

    #[test]
    fn bad_configs_name_the_problem() {
        let mut c = ExperimentConfig::preset(Preset::Quick);
        c.rooms = "2-5".into();
        let e = c.validate("x.toml").unwrap_err().to_string();
        assert!(e.starts_with("x.toml: rooms"), "{e}");
        let mut c = ExperimentConfig::preset(Preset::Quick);
        c.sweep = vec![1.5];
        assert!(c.validate("x").unwrap_err().to_string().contains("(0, 1)"));
        let mut c = ExperimentConfig::preset(Preset::Quick);
        c.name = "../elsewhere".into();
        assert!(c.validate("x").unwrap_err().to_string().contains("folder"));
        let mut c = ExperimentConfig::preset(Preset::Quick);
        c.seeds = vec![1, 2, 1];
        assert!(c.validate("x").unwrap_err().to_string().contains("repeat"));
        let e = ExperimentConfig::from_toml("name = 3", "y.toml").unwrap_err();
        assert!(e.to_string().starts_with("y.toml: not a valid"), "{e}");
        let mut c = ExperimentConfig::preset(Preset::Quick);
        c.storeys = 4;
        let e = c.validate("x").unwrap_err().to_string();
        assert!(e.contains("storeys must be 1 to 3"), "{e}");
        c.storeys = 3;
        c.rooms = "10-12".into();
        let e = c.validate("x").unwrap_err().to_string();
        assert!(e.contains("at most 10 rooms"), "{e}");
    }

    #[test]
    fn storeys_default_to_one_and_round_trip() {
        let c = ExperimentConfig::preset(Preset::Quick);
        assert_eq!(c.storeys, 1);
        assert!(!c.to_toml().unwrap().contains("storeys"));
        let mut two = c.clone();
        two.storeys = 2;
        let text = two.to_toml().unwrap();
        assert!(text.contains("storeys = 2"), "{text}");
        let again = ExperimentConfig::from_toml(&text, "again").unwrap();
        assert_eq!(again, two);
        again.validate("again").unwrap();
    }
}
