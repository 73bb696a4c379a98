//! How hard an ObjectNav episode is: how far the goal is, how many
//! instances there are, whether the start already sees one or shares its
//! room, and how much of the home counts as success. The paper's claim is
//! about search; an episode whose start sees the goal needs none.

use std::collections::BTreeSet;

use homeseek_geometry::math::Point3;
use homeseek_render::Rasterizer;
use serde::{Deserialize, Serialize};

use crate::env::{AgentPose, Env};
use crate::error::TaskError;
use crate::objectnav::explorer::spot_goal;
use crate::objectnav::{Explorer, ObjectNavEnv, ObjectNavEpisode};

/// An episode's difficulty measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Difficulty {
    /// Geodesic from the start to the nearest view point, metres.
    pub geodesic_distance: f32,
    /// Goal instances (distinct objects of the category).
    pub goal_instances: usize,
    /// Whether turning on the spot at the start (a full turn in the task's
    /// turn steps) sees a goal instance as the explorer recognises one
    /// (its semantic camera, pixel count and range).
    pub visible_from_start: bool,
    /// Whether the start's room holds a goal instance.
    pub goal_in_start_room: bool,
    /// The success zone (the view points' grid cells, from which STOP
    /// succeeds) as a share of the navigable area.
    pub success_zone_share: f32,
}

impl Difficulty {
    /// Measures `episode` (its goals resolved) in `env`'s home, spotting as
    /// `sighting` does. Resets `env` to the episode's start.
    ///
    /// ```
    /// use homeseek_geometry::procgen::{HomeParams, generate_home};
    /// use homeseek_tasks::{Difficulty, Explorer, ObjectNavEnv, ObjectNavGenParams, SceneContext, TaskConfig};
    ///
    /// let scene = generate_home(&HomeParams { rooms: 4, ..HomeParams::default() }, 2)?;
    /// let mut config = TaskConfig::objectnav();
    /// config.sensor.rgb = false;
    /// config.sensor.depth = false;
    /// let ctx = SceneContext::new(scene, &config)?;
    /// let mut rng = rand_pcg::Pcg64Mcg::new(5);
    /// let mut d = homeseek_tasks::objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 3, &ObjectNavGenParams::default(), &mut rng)?;
    /// d.resolve_goals()?;
    /// let mut env = ObjectNavEnv::new(&ctx, config)?;
    /// for e in &d.episodes {
    ///     let m = Difficulty::measure(&mut env, e, &Explorer::default())?;
    ///     assert!(m.geodesic_distance >= 1.0 && m.goal_instances >= 1);
    ///     assert!(m.success_zone_share > 0.0 && m.success_zone_share < 1.0);
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn measure(
        env: &mut ObjectNavEnv<'_>,
        episode: &ObjectNavEpisode,
        sighting: &Explorer,
    ) -> Result<Difficulty, TaskError> {
        let bad = |problem: &str| TaskError::InvalidEpisode {
            episode: episode.episode_id.clone(),
            problem: problem.into(),
        };
        if episode.goals.is_empty() {
            return Err(bad("has no goals (resolve them first)"));
        }
        env.reset(episode)?;
        let ctx = env.context();
        let config = env.config().clone();
        let start = env.pose().ok_or_else(|| bad("did not start"))?;
        let goal_ids: BTreeSet<u32> = episode.goals.iter().map(|g| g.object_id.get()).collect();

        let vps: Vec<Point3> = episode
            .goals
            .iter()
            .flat_map(|g| g.view_points.iter())
            .map(|v| Point3::from(v.agent_state.position))
            .collect();
        let geodesic_distance = ctx.nav.geodesic_field(&vps)?.distance(&start.position)?;

        // A full turn on the spot, one camera per heading.
        let raster = Rasterizer::new(&ctx.scene.mesh);
        let turn = config.turn_deg.to_radians();
        let headings = ((core::f32::consts::TAU / turn).round() as usize).max(1);
        let sight = sighting.sighting();
        let mut visible_from_start = false;
        for k in 0..headings {
            let pose = AgentPose {
                yaw: start.yaw + k as f32 * turn,
                ..start
            };
            if spot_goal(&raster, &config, &pose, &sight, &goal_ids)?.is_some() {
                visible_from_start = true;
                break;
            }
        }

        let lift = |p: &Point3| Point3::new(p.x, p.y + 0.1, p.z);
        let start_room = ctx.scene.room_at(&lift(&start.position)).map(|r| r.id);
        let goal_in_start_room = start_room.is_some()
            && ctx
                .scene
                .objects
                .iter()
                .filter(|o| goal_ids.contains(&o.instance_id.get()))
                .any(|o| o.room == start_room);

        // View points lie on a grid: count its distinct cells.
        let grid = crate::objectnav::ObjectNavGenParams::default().view_grid;
        let cells: BTreeSet<(i64, i64, i64)> = vps
            .iter()
            .map(|p| {
                let q = |x: f32| (x / grid).round() as i64;
                (q(p.x), q(p.y), q(p.z))
            })
            .collect();
        let area = ctx.nav.navigable_area();
        let success_zone_share = if area > 0.0 {
            (cells.len() as f32 * grid * grid / area).min(1.0)
        } else {
            0.0
        };
        Ok(Difficulty {
            geodesic_distance,
            goal_instances: goal_ids.len(),
            visible_from_start,
            goal_in_start_room,
            success_zone_share,
        })
    }
}
