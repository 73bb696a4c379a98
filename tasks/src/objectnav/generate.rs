//! ObjectNav episode generation, as `reference/habitat.md` §3.4.

use std::collections::BTreeMap;

use homeseek_geometry::math::{Point3, Vector3, yaw_rotation};
use homeseek_geometry::{
    CategoryMap, MP3D_OBJECTNAV, ObjectCategory, RayCaster, Scene, SceneObject,
};
use homeseek_nav::NavMesh;
use rand_core::Rng;

use crate::error::TaskError;
use crate::objectnav::{EpisodeInfo, ObjectGoal, ObjectNavDataset, ObjectNavEpisode, ViewPoint};
use crate::schema::AgentStateRecord;

/// The rules of ObjectNav episode generation.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectNavGenParams {
    /// View-point grid spacing (0.09 m: MP3D's, half the agent radius).
    pub view_grid: f32,
    /// View points lie within this of the object's boxes, on the floor plane (1 m).
    pub view_max_distance: f32,
    /// Camera height for the visibility test (0.88 m).
    pub sensor_height: f32,
    /// Sample rays per view point for the visibility score (12).
    pub visibility_samples: usize,
    /// Starts need an island at least this large (1.5 m, `ISLAND_RADIUS_LIMIT`).
    pub island_radius_limit: f32,
    /// Nearest geodesic from the start to a view point allowed (1.0 m).
    pub closest_distance: f32,
    /// Farthest allowed (30 m).
    pub furthest_distance: f32,
    /// Below this geodesic/Euclidean ratio an episode is kept only with
    /// probability `20 (ratio − 0.98)²` (1.05).
    pub ratio_threshold: f32,
    /// Start draws per episode before giving up (1000).
    pub max_tries: usize,
    /// The goal categories and their ids (MP3D's 21).
    pub categories: CategoryMap,
}

impl Default for ObjectNavGenParams {
    fn default() -> Self {
        ObjectNavGenParams {
            view_grid: 0.09,
            view_max_distance: 1.0,
            sensor_height: 0.88,
            visibility_samples: 12,
            island_radius_limit: 1.5,
            closest_distance: 1.0,
            furthest_distance: 30.0,
            ratio_threshold: 1.05,
            max_tries: 1000,
            categories: MP3D_OBJECTNAV,
        }
    }
}

/// The keep-probability of a start whose geodesic/Euclidean ratio is below
/// the threshold: `20 (ratio − 0.98)²`, capped at 1 (Habitat's `_ratio_sample_rate`).
pub fn ratio_sample_rate(ratio: f32) -> f32 {
    (20.0 * (ratio - 0.98) * (ratio - 0.98)).min(1.0)
}

fn unit<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The view points of one object: grid points (spacing `view_grid`) within
/// `view_max_distance` of its oriented and axis-aligned boxes on the floor
/// plane, dropped onto the navmesh (within 0.5 m of its level's floor), from
/// whose camera (`sensor_height` up) at least one of the object's sample
/// points is hit first by a ray: the object is actually visible, not merely
/// near. Each faces the object's box centre; `iou` is the fraction of sample
/// rays that reach it. Sorted by score, best first.
pub fn view_points(
    scene: &Scene,
    nav: &NavMesh,
    caster: &RayCaster,
    object: &SceneObject,
    params: &ObjectNavGenParams,
) -> Result<Vec<ViewPoint>, TaskError> {
    let floor_y = scene
        .levels
        .iter()
        .find(|l| l.index == object.level)
        .map_or(object.aabb.min.y, |l| l.floor_y);
    let samples = object_samples(scene, object, params.visibility_samples);
    let c = object.aabb.center();
    let half = object.aabb.half_extents();
    let reach = params.view_max_distance;
    let g = params.view_grid;
    let nx = ((half.x + reach) / g).floor() as i32;
    let nz = ((half.z + reach) / g).floor() as i32;
    let mut out = Vec::new();
    for i in -nx..=nx {
        for k in -nz..=nz {
            let q = Point3::new(c.x + i as f32 * g, c.y, c.z + k as f32 * g);
            if object.obb.distance_to_point(&q) > reach || object.aabb.distance_to_point(&q) > reach
            {
                continue;
            }
            let probe = Point3::new(q.x, floor_y, q.z);
            if !nav.is_navigable(&probe, 0.5)? {
                continue;
            }
            let Some(p) = nav.snap_point(&probe)? else {
                continue;
            };
            let eye = Point3::new(p.x, p.y + params.sensor_height, p.z);
            let mut seen = 0usize;
            for s in &samples {
                let d = s - eye;
                let dist = d.norm();
                if dist < 1e-4 {
                    continue;
                }
                if let Some(hit) = caster.cast(&eye, &d, dist + 0.05)?
                    && hit.instance_id == object.instance_id
                {
                    seen += 1;
                }
            }
            if seen == 0 {
                continue;
            }
            let yaw = libm::atan2f(-(c.x - p.x), -(c.z - p.z));
            out.push(ViewPoint {
                agent_state: AgentStateRecord::new(&p, &yaw_rotation(yaw)),
                iou: seen as f32 / samples.len().max(1) as f32,
            });
        }
    }
    out.sort_by(|a, b| b.iou.total_cmp(&a.iou));
    Ok(out)
}

/// Points on the object to aim visibility rays at: its box centre and the
/// centroids of evenly spread triangles, pulled 1 cm toward the centre.
fn object_samples(scene: &Scene, object: &SceneObject, n: usize) -> Vec<Point3> {
    let c = object.obb.center;
    let mut out = vec![c];
    let tris = object.triangles.clone();
    let count = tris.len();
    if count > 0 && n > 1 {
        for j in 0..(n - 1) {
            let t = tris.start + j * count / (n - 1);
            let [a, b, d] = scene.mesh.triangle(t);
            let centroid = Point3::from((a.coords + b.coords + d.coords) / 3.0);
            let v = c - centroid;
            let nudge = if v.norm() > 0.01 {
                v.normalize() * 0.01
            } else {
                Vector3::zeros()
            };
            out.push(centroid + nudge);
        }
    }
    out
}

/// Every goal instance of every category of `params.categories` in the
/// scene that has at least one view point, keyed by category.
pub fn scene_goals(
    scene: &Scene,
    nav: &NavMesh,
    params: &ObjectNavGenParams,
) -> Result<BTreeMap<ObjectCategory, Vec<ObjectGoal>>, TaskError> {
    let caster = RayCaster::new(&scene.mesh);
    let mut by_category: BTreeMap<ObjectCategory, Vec<ObjectGoal>> = BTreeMap::new();
    for object in &scene.objects {
        let Some(name) = params.categories.dataset_name(object.category) else {
            continue;
        };
        let vps = view_points(scene, nav, &caster, object, params)?;
        if vps.is_empty() {
            continue;
        }
        let c = object.aabb.center();
        let room = object.room.and_then(|r| scene.room(r));
        by_category
            .entry(object.category)
            .or_default()
            .push(ObjectGoal {
                position: [c.x, c.y, c.z],
                radius: None,
                object_id: object.instance_id,
                object_name: Some(format!(
                    "{}_{}_{}",
                    object.level,
                    object.room.map_or(-1, |r| r as i64),
                    object.instance_id
                )),
                object_category: name.to_string(),
                room_id: object.room.map(|r| r.to_string()),
                room_name: room.map(|r| r.category.name().to_string()),
                view_points: vps,
                extra: BTreeMap::new(),
            });
    }
    Ok(by_category)
}

/// One ObjectNav episode for `goals` (every instance of the category):
/// starts drawn uniformly on the navmesh, kept when the island's radius is
/// at least the limit, every instance is reachable, the nearest view point
/// is within the distance limits, and the geodesic/Euclidean ratio passes
/// (or wins the `20 (r − 0.98)²` draw); random yaw.
pub fn objectnav_episode<R: Rng + ?Sized>(
    nav: &NavMesh,
    scene_id: &str,
    episode_id: String,
    goals: &[ObjectGoal],
    params: &ObjectNavGenParams,
    rng: &mut R,
) -> Result<ObjectNavEpisode, TaskError> {
    let category = goals
        .first()
        .map(|g| g.object_category.clone())
        .ok_or_else(|| TaskError::Generation {
            scene: scene_id.into(),
            problem: "no goal instances".into(),
        })?;
    let fields = goals
        .iter()
        .map(|g| {
            let vps: Vec<Point3> = g
                .view_points
                .iter()
                .map(|v| {
                    let p = v.agent_state.position;
                    Point3::new(p[0], p[1], p[2])
                })
                .collect();
            nav.geodesic_field(&vps)
        })
        .collect::<Result<Vec<_>, _>>()?;
    for _ in 0..params.max_tries {
        let start = nav.random_navigable_point(rng, None)?.point;
        if nav.island_radius_at(&start)? < params.island_radius_limit {
            continue;
        }
        let mut best: Option<(f32, usize)> = None;
        let mut all_reachable = true;
        for (i, f) in fields.iter().enumerate() {
            let d = f.distance(&start)?;
            if !d.is_finite() {
                all_reachable = false;
                break;
            }
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, i));
            }
        }
        let Some((d, closest)) = best.filter(|_| all_reachable) else {
            continue;
        };
        if d < params.closest_distance || d > params.furthest_distance {
            continue;
        }
        let g = goals[closest].position;
        let euclid = (start - Point3::new(g[0], g[1], g[2])).norm();
        let ratio = if euclid > 0.0 {
            d / euclid
        } else {
            f32::INFINITY
        };
        if ratio < params.ratio_threshold && unit(rng) > ratio_sample_rate(ratio) {
            continue;
        }
        let yaw = unit(rng) * core::f32::consts::TAU;
        let rotation = yaw_rotation(yaw);
        return Ok(ObjectNavEpisode {
            episode_id,
            scene_id: scene_id.into(),
            start_position: [start.x, start.y, start.z],
            start_rotation: homeseek_geometry::math::quat_to_xyzw(&rotation),
            object_category: category,
            info: Some(EpisodeInfo {
                geodesic_distance: Some(d),
                euclidean_distance: Some(euclid),
                closest_goal_object_id: Some(goals[closest].object_id),
                extra: BTreeMap::new(),
            }),
            goals: Vec::new(),
            start_room: None,
            shortest_paths: None,
            reference_replay: None,
            extra: BTreeMap::new(),
        });
    }
    Err(TaskError::Generation {
        scene: scene_id.into(),
        problem: format!(
            "no valid start for {category} in {} draws",
            params.max_tries
        ),
    })
}

/// A scene's content file: `count` episodes over the goal categories present
/// (drawn uniformly per episode), with `goals_by_category` and the category
/// maps. Categories for which no start can be found are skipped; an error
/// only when the scene has no usable category at all.
pub fn objectnav_dataset<R: Rng + ?Sized>(
    scene: &Scene,
    nav: &NavMesh,
    scene_id: &str,
    count: usize,
    params: &ObjectNavGenParams,
    rng: &mut R,
) -> Result<ObjectNavDataset, TaskError> {
    let goals = scene_goals(scene, nav, params)?;
    let mut dataset = ObjectNavDataset::with_categories(&params.categories);
    let basename = scene_id.rsplit('/').next().unwrap_or(scene_id).to_string();
    let mut usable: Vec<(ObjectCategory, Vec<ObjectGoal>)> = goals.into_iter().collect();
    for (_, g) in &usable {
        dataset
            .goals_by_category
            .insert(format!("{basename}_{}", g[0].object_category), g.clone());
    }
    let mut made = 0;
    let mut k = 0;
    while made < count {
        if usable.is_empty() {
            return Err(TaskError::Generation {
                scene: scene_id.into(),
                problem: "no goal category has a reachable start".into(),
            });
        }
        let pick = (rng.next_u32() as usize) % usable.len();
        match objectnav_episode(
            nav,
            scene_id,
            made.to_string(),
            &usable[pick].1,
            params,
            rng,
        ) {
            Ok(e) => {
                dataset.episodes.push(e);
                made += 1;
            }
            Err(TaskError::Generation { .. }) => {
                usable.remove(pick);
            }
            Err(e) => return Err(e),
        }
        k += 1;
        if k > count * 100 + 100 {
            break;
        }
    }
    Ok(dataset)
}
