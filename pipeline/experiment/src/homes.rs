//! The experiment's homes and their episodes, each from its own seed.

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::{ObjectNavDataset, ObjectNavGenParams, SceneContext, objectnav_dataset};
use rand_pcg::Pcg64Mcg;

use crate::config::ExperimentConfig;
use crate::error::{ExperimentError, Result};
use crate::progress::{Event, Observer, Split, Stage};

/// A generated home, ready for the task: its scene, navmesh and the scene
/// id its episodes name.
pub(crate) struct Home {
    pub(crate) ctx: SceneContext,
    pub(crate) id: String,
}

/// `count` homes from seed `first` on; the room count cycles through the
/// config's range with the seed.
pub(crate) fn make_homes(
    c: &ExperimentConfig,
    split: Split,
    first: u64,
    count: u64,
    observer: &dyn Observer,
) -> Result<Vec<Home>> {
    let (lo, hi) = c.room_range().map_err(|problem| ExperimentError::Config {
        what: c.name.clone(),
        problem,
    })?;
    let stage = Stage::Homes(split);
    observer.observe(Event::Begin {
        stage,
        total: count,
    });
    let mut out = Vec::new();
    for k in 0..count {
        let seed = first + k;
        let params = HomeParams {
            rooms: lo + (seed % (hi - lo + 1) as u64) as usize,
            ..HomeParams::default()
        };
        let scene = generate_home(&params, seed)?;
        let id = format!("homeseek/{}.glb", scene.name);
        let ctx = SceneContext::new(scene, &c.task_config())?;
        out.push(Home { ctx, id });
        observer.observe(Event::Advance { stage });
    }
    observer.observe(Event::End { stage });
    Ok(out)
}

/// `count` ObjectNav episodes in a home, goals resolved.
pub(crate) fn episodes(home: &Home, count: usize, seed: u64) -> Result<ObjectNavDataset> {
    let mut rng = Pcg64Mcg::new(seed as u128 ^ 0xe915_0de5);
    let mut d = objectnav_dataset(
        &home.ctx.scene,
        &home.ctx.nav,
        &home.id,
        count,
        &ObjectNavGenParams::default(),
        &mut rng,
    )?;
    d.resolve_goals()?;
    Ok(d)
}

/// The seed of a validation home's episodes.
pub(crate) fn val_episode_seed(c: &ExperimentConfig, h: usize) -> u64 {
    c.val_seed + 1000 + h as u64
}
