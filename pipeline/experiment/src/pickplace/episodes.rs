//! The Pick-and-Place experiment's episodes: the training episodes and the
//! paper's three evaluation splits, each from its own seed, every one
//! solvable (the shortest-path demonstrator completes it).

use homeseek_tasks::{
    InstructionSet, PickPlaceDataset, PickPlaceDemonstration, PickPlaceEnv, PickPlaceEpisode,
    PickPlaceGenParams, pickplace_dataset, pickplace_shortest_path_demo,
};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::config::ExperimentConfig;
use crate::error::Result;
use crate::homes::Home;

/// The paper's three Pick-and-Place evaluation splits (Table
/// "Pick-and-place results").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PickPlaceSplit {
    /// New initialisations: new places of the object, new starts, in the
    /// training homes, with the training instructions.
    NewInits,
    /// New instructions: object-receptacle pairs and phrasings held out of
    /// training, in the training homes.
    NewInstructions,
    /// New homes: homes never trained in, with the training instructions.
    NewHomes,
}

impl PickPlaceSplit {
    /// The three, in the paper's order.
    pub const ALL: [PickPlaceSplit; 3] = [
        PickPlaceSplit::NewInits,
        PickPlaceSplit::NewInstructions,
        PickPlaceSplit::NewHomes,
    ];

    /// The split's folder name in the run's datasets.
    pub fn key(self) -> &'static str {
        match self {
            PickPlaceSplit::NewInits => "new_inits",
            PickPlaceSplit::NewInstructions => "new_instructions",
            PickPlaceSplit::NewHomes => "new_homes",
        }
    }

    /// The name in reports.
    pub fn label(self) -> &'static str {
        match self {
            PickPlaceSplit::NewInits => "new initialisations",
            PickPlaceSplit::NewInstructions => "new instructions",
            PickPlaceSplit::NewHomes => "new homes",
        }
    }

    /// The paper's test-split numbers (success %, SPL %) for IL on shortest
    /// paths, IL on human demonstrations and humans.
    pub fn paper(self) -> [(f64, f64); 3] {
        match self {
            PickPlaceSplit::NewInits => [(1.7, 1.6), (17.5, 9.8), (89.1, 21.9)],
            PickPlaceSplit::NewInstructions => [(1.1, 1.0), (15.1, 8.3), (86.1, 20.5)],
            PickPlaceSplit::NewHomes => [(0.2, 0.3), (8.3, 4.1), (94.9, 20.5)],
        }
    }

    /// The instructions the split draws from.
    pub fn instructions(self) -> InstructionSet {
        match self {
            PickPlaceSplit::NewInstructions => InstructionSet::Unseen,
            _ => InstructionSet::Seen,
        }
    }
}

/// The generation rules of the experiment's episodes.
pub(crate) fn gen_params(instructions: InstructionSet) -> PickPlaceGenParams {
    PickPlaceGenParams {
        instructions,
        randomize_object: true,
        ..PickPlaceGenParams::default()
    }
}

/// `count` solvable episodes in a home: drawn from `seed`, kept when the
/// shortest-path demonstrator completes them (a few draws fail: an object
/// placed where the pointer cannot reach it), numbered in order, each with
/// that demonstration (so nothing runs it again). Draws stop after
/// `count * 4` tries, so a home that allows few episodes gives fewer.
pub(crate) fn solvable_episodes(
    c: &ExperimentConfig,
    home: &Home,
    count: usize,
    instructions: InstructionSet,
    seed: u64,
) -> Result<(PickPlaceDataset, Vec<PickPlaceDemonstration>)> {
    let mut rng = Pcg64Mcg::new(seed as u128 ^ 0x9c4a_11ce);
    let mut d = pickplace_dataset(
        &home.ctx.scene,
        &home.ctx.nav,
        &home.id,
        count * 4,
        &gen_params(instructions),
        &mut rng,
    )?;
    let mut env = PickPlaceEnv::new(&home.ctx, c.blind_task_config())?;
    let mut kept: Vec<PickPlaceEpisode> = Vec::new();
    let mut demos = Vec::new();
    for e in &d.episodes {
        if kept.len() == count {
            break;
        }
        if let Ok(mut demo) = pickplace_shortest_path_demo(&mut env, e)
            && demo.metrics.success > 0.5
        {
            let mut e = e.clone();
            e.episode_id = kept.len().to_string();
            demo.episode.episode_id = e.episode_id.clone();
            kept.push(e);
            demos.push(demo);
        }
    }
    d.episodes = kept;
    Ok((d, demos))
}
