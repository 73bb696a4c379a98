//! The random walker: a difficulty baseline that knows no map and learns
//! nothing. It walks at random until the goal mask (the policy's own
//! semantic input) shows a goal instance, then steers toward it and stops
//! when it is close. If it does well, the homes need no search.

use std::collections::BTreeSet;

use rand_core::Rng;

use crate::action::Action;
use crate::env::{Env, Observations};
use crate::error::TaskError;
use crate::objectnav::demo::step_recorded;
use crate::objectnav::{Demonstration, ObjectNavEnv, ObjectNavEpisode};

/// The random walker's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomWalker {
    /// Seed of its coin flips (mixed with the episode id).
    pub seed: u64,
    /// Chance per step of a random turn while wandering (0.15).
    pub turn_chance: f32,
    /// Goal pixels that count as seeing a goal (2).
    pub min_pixels: usize,
    /// Stops when the nearest goal pixel is this close, metres (0.9: within
    /// the 1 m of ObjectNav's view points).
    pub stop_depth: f32,
}

impl Default for RandomWalker {
    fn default() -> Self {
        RandomWalker {
            seed: 0,
            turn_chance: 0.15,
            min_pixels: 2,
            stop_depth: 0.9,
        }
    }
}

impl RandomWalker {
    /// Plays `episode` in `env`, which must have the depth and semantic
    /// sensors; returns it with its `reference_replay` and measures.
    ///
    /// ```
    /// use homeseek_geometry::procgen::{HomeParams, generate_home};
    /// use homeseek_tasks::{ObjectNavEnv, ObjectNavGenParams, RandomWalker, SceneContext, TaskConfig};
    ///
    /// let scene = generate_home(&HomeParams { rooms: 4, ..HomeParams::default() }, 2)?;
    /// let mut config = TaskConfig::objectnav().with_resolution(32, 32);
    /// config.sensor.semantic = true;
    /// let ctx = SceneContext::new(scene, &config)?;
    /// let mut rng = rand_pcg::Pcg64Mcg::new(5);
    /// let mut d = homeseek_tasks::objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 1, &ObjectNavGenParams::default(), &mut rng)?;
    /// d.resolve_goals()?;
    /// let mut env = ObjectNavEnv::new(&ctx, config)?;
    /// let played = RandomWalker::default().play(&mut env, &d.episodes[0])?;
    /// assert!(played.metrics.steps >= 1);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn play(
        &self,
        env: &mut ObjectNavEnv<'_>,
        episode: &ObjectNavEpisode,
    ) -> Result<Demonstration, TaskError> {
        let s = env.config().sensor;
        if !(s.depth && s.semantic) {
            return Err(TaskError::Config(
                "the random walker sees through the depth and semantic sensors: turn both on"
                    .into(),
            ));
        }
        let goal_ids: BTreeSet<u32> = episode.goals.iter().map(|g| g.object_id.get()).collect();
        let metres = |d: f32| {
            if s.normalize_depth {
                s.depth_range[0] + d * (s.depth_range[1] - s.depth_range[0])
            } else {
                d
            }
        };
        // Turn toward the goal only when a turn brings it nearer the centre:
        // one turn moves it by turn / HFOV of the image's width.
        let config = env.config();
        let deadband = 0.5 * config.turn_deg / s.hfov_deg + 0.02;
        let mut rng = rand_pcg::Pcg64Mcg::new(
            u128::from(self.seed) << 64 | u128::from(fnv(&episode.episode_id)),
        );
        let mut obs = env.reset(episode)?;
        let mut replay = vec![env.record(Action::Stop).expect("running")];
        let (mut collided, mut turns_left, mut turning) = (false, 0u32, Action::TurnLeft);
        loop {
            let action = match self.sighting(&obs, &goal_ids, &metres) {
                Some((_, nearest)) if nearest <= self.stop_depth => Action::Stop,
                Some((offset, _)) if offset < -deadband => Action::TurnLeft,
                Some((offset, _)) if offset > deadband => Action::TurnRight,
                Some(_) if !collided => Action::MoveForward,
                // Wandering: keep turning, or turn after a bump or by chance.
                _ => {
                    if turns_left == 0 && (collided || unit(&mut rng) < self.turn_chance) {
                        turns_left = 1 + rng.next_u32() % 4;
                        turning = if rng.next_u32().is_multiple_of(2) {
                            Action::TurnLeft
                        } else {
                            Action::TurnRight
                        };
                    }
                    if turns_left > 0 {
                        turns_left -= 1;
                        turning
                    } else {
                        Action::MoveForward
                    }
                }
            };
            let result = step_recorded(env, action, &mut replay)?;
            collided = result.collided;
            if result.done {
                let mut episode = episode.clone();
                episode.reference_replay = Some(replay);
                return Ok(Demonstration {
                    episode,
                    metrics: result.metrics,
                });
            }
            obs = result.observations;
        }
    }

    /// Where the goal mask shows a goal: the goal pixels' mean column as an
    /// offset from the centre (-0.5 to 0.5) and the nearest one's depth in
    /// metres; `None` under `min_pixels`.
    fn sighting(
        &self,
        obs: &Observations,
        goal_ids: &BTreeSet<u32>,
        metres: &dyn Fn(f32) -> f32,
    ) -> Option<(f32, f32)> {
        let (semantic, depth) = (obs.semantic.as_ref()?, obs.depth.as_ref()?);
        let w = obs.size[0].max(1) as usize;
        let (mut n, mut columns, mut nearest) = (0usize, 0.0f32, f32::INFINITY);
        for (i, (id, d)) in semantic.iter().zip(depth).enumerate() {
            if goal_ids.contains(id) {
                n += 1;
                columns += (i % w) as f32 + 0.5;
                nearest = nearest.min(metres(*d));
            }
        }
        (n >= self.min_pixels).then(|| (columns / n as f32 / w as f32 - 0.5, nearest))
    }
}

fn unit(rng: &mut impl Rng) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// FNV-1a of a name: a stable per-episode seed.
fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
