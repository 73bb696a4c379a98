//! The experiment's homes and their episodes, each from its own seed.

use std::path::Path;

use homeseek_geometry::formats::sweethome3d::{DEFAULT_DIR, SweetHome3d};
use homeseek_geometry::procgen::library::{FurnitureLibrary, TexturedModels};
use homeseek_geometry::procgen::{HomeParams, generate_furnished_home, generate_home};
use homeseek_tasks::{
    Difficulty, Explorer, ObjectNavDataset, ObjectNavEnv, ObjectNavGenParams, SceneContext,
    objectnav_dataset,
};
use rand_pcg::Pcg64Mcg;

use crate::config::{ExperimentConfig, Furniture, TEXTURED_SHARE};
use crate::error::{ExperimentError, Result};
use crate::parallel::map_indices;
use crate::progress::{Event, Observer, Split, Stage};

/// A generated home, ready for the task: its scene, navmesh and the scene
/// id its episodes name.
pub(crate) struct Home {
    pub(crate) ctx: SceneContext,
    pub(crate) id: String,
}

/// Makes the experiment's homes: the config's room range and its furniture
/// library, opened once per run (the Sweet Home 3D catalogues take seconds
/// to scan) and shared by every split.
pub(crate) struct HomeMaker<'c> {
    config: &'c ExperimentConfig,
    rooms: (usize, usize),
    library: Option<Furnishings>,
}

impl<'c> HomeMaker<'c> {
    /// Checks the room range and opens the furniture library.
    pub(crate) fn new(c: &'c ExperimentConfig) -> Result<Self> {
        let config_error = |problem| ExperimentError::Config {
            what: c.name.clone(),
            problem,
        };
        let rooms = c.room_range().map_err(config_error)?;
        let library =
            furniture_library(c.furniture, c.furniture_dir.as_deref()).map_err(config_error)?;
        Ok(HomeMaker {
            config: c,
            rooms,
            library,
        })
    }

    /// `count` homes from seed `first` on; the room count cycles through
    /// the config's range with the seed.
    pub(crate) fn make(
        &self,
        split: Split,
        first: u64,
        count: u64,
        observer: &dyn Observer,
    ) -> Result<Vec<Home>> {
        let (lo, hi) = self.rooms;
        let stage = Stage::Homes(split);
        observer.observe(Event::Begin {
            stage,
            total: count,
        });
        // Each home depends on its seed alone: built on every core.
        let out = map_indices(count as usize, |k| {
            let seed = first + k as u64;
            let params = HomeParams {
                rooms: lo + (seed % (hi - lo + 1) as u64) as usize,
                storeys: self.config.storeys,
                ..HomeParams::default()
            };
            let scene = match &self.library {
                None => generate_home(&params, seed)?,
                Some(l) => generate_furnished_home(&params, seed, l.library())?,
            };
            let id = format!("homeseek/{}.glb", scene.name);
            let ctx = SceneContext::new(scene, &self.config.task_config())?;
            observer.observe(Event::Advance { stage });
            Ok(Home { ctx, id })
        })?;
        observer.observe(Event::End { stage });
        Ok(out)
    }
}

/// The models a run furnishes its homes with, and one line on them.
pub struct Furnishings {
    library: Box<dyn FurnitureLibrary + Send + Sync>,
    description: String,
}

impl std::fmt::Debug for Furnishings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Furnishings")
            .field("description", &self.description)
            .finish_non_exhaustive()
    }
}

impl Furnishings {
    /// The library, as the generator takes it.
    pub fn library(&self) -> &dyn FurnitureLibrary {
        &*self.library
    }

    /// One line on what the library holds, e.g. `furniture   266 Sweet
    /// Home 3D models from 5 catalogues`.
    pub fn describe(&self) -> &str {
        &self.description
    }
}

/// The library `furniture` furnishes homes from: none for the built-in
/// shapes, or the Sweet Home 3D catalogues in `dir` (default
/// [`DEFAULT_DIR`]), all their models or the mostly textured ones. The
/// error says what is missing and how to install it.
///
/// ```
/// use homeseek_experiment::{furniture_library, Furniture};
/// assert!(furniture_library(Furniture::Builtin, None).unwrap().is_none());
/// let err = furniture_library(Furniture::Sweethome3d, Some("/no/such/dir".as_ref())).unwrap_err();
/// assert!(err.contains("apt-get install sweethome3d-furniture"));
/// ```
pub fn furniture_library(
    furniture: Furniture,
    dir: Option<&Path>,
) -> Result<Option<Furnishings>, String> {
    let open = || {
        SweetHome3d::open_dir(dir.unwrap_or(Path::new(DEFAULT_DIR)))
            .map_err(|e| format!("Sweet Home 3D furniture: {e}"))
    };
    match furniture {
        Furniture::Builtin => Ok(None),
        Furniture::Sweethome3d => {
            let library = open()?;
            Ok(Some(Furnishings {
                description: library.describe(),
                library: Box::new(library),
            }))
        }
        Furniture::Sweethome3dTextured => {
            let all = open()?;
            let description = all.describe();
            let library = TexturedModels::new(all, TEXTURED_SHARE)
                .map_err(|e| format!("Sweet Home 3D furniture: {e}"))?;
            Ok(Some(Furnishings {
                description: format!(
                    "{description}; {} of them mostly textured, used alone",
                    library.models().len()
                ),
                library: Box::new(library),
            }))
        }
    }
}

/// `count` ObjectNav episodes in a home, goals resolved, each passing the
/// config's [`crate::EpisodeFilter`]: the generator's episodes are drawn in rounds
/// from one stream and the ones that pass kept, numbered in order.
pub(crate) fn episodes(
    c: &ExperimentConfig,
    home: &Home,
    count: usize,
    seed: u64,
) -> Result<ObjectNavDataset> {
    let mut rng = Pcg64Mcg::new(seed as u128 ^ 0xe915_0de5);
    let draw = |rng: &mut Pcg64Mcg| -> Result<ObjectNavDataset> {
        let mut d = objectnav_dataset(
            &home.ctx.scene,
            &home.ctx.nav,
            &home.id,
            count,
            &ObjectNavGenParams::default(),
            rng,
        )?;
        d.resolve_goals()?;
        Ok(d)
    };
    let filter = &c.episode_filter;
    if filter.is_none() {
        return draw(&mut rng);
    }
    let mut env = ObjectNavEnv::new(&home.ctx, c.blind_task_config())?;
    let sighting = Explorer::default();
    let mut out: Option<ObjectNavDataset> = None;
    let mut kept = Vec::new();
    for _ in 0..FILTER_ROUNDS {
        let mut d = draw(&mut rng)?;
        for e in std::mem::take(&mut d.episodes) {
            if kept.len() < count && filter.passes(&Difficulty::measure(&mut env, &e, &sighting)?) {
                kept.push(e);
            }
        }
        match &mut out {
            None => out = Some(d),
            Some(o) => o.goals_by_category.extend(d.goals_by_category),
        }
        if kept.len() == count {
            break;
        }
    }
    if kept.len() < count {
        return Err(ExperimentError::Config {
            what: c.name.clone(),
            problem: format!(
                "{}: only {} of {count} episodes pass the episode filter ({}) in {FILTER_ROUNDS} rounds of {count}: the home is too small for it",
                home.id,
                kept.len(),
                filter.describe()
            ),
        });
    }
    for (k, e) in kept.iter_mut().enumerate() {
        e.episode_id = k.to_string();
    }
    let mut d = out.expect("at least one round");
    d.episodes = kept;
    Ok(d)
}

/// Rounds of the generator's episodes an episode filter may draw.
const FILTER_ROUNDS: usize = 8;

/// The seed of a validation home's episodes.
pub(crate) fn val_episode_seed(c: &ExperimentConfig, h: usize) -> u64 {
    c.val_seed + 1000 + h as u64
}
