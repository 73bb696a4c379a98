//! Env steps per second for ObjectNav on one core, and the per-step cost of
//! the measures with many goal view points.
//!
//! Habitat's ObjectNav ran 15.5 steps/s against PointNav's 40 because its
//! multi-goal distance is recomputed per step; homeseek's distance comes from
//! a per-episode geodesic field, so 500 view points must cost what 5 do.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::*;
use rand_core::Rng;
use rand_pcg::Pcg64Mcg;

/// The home of seed 7 with `rooms` rooms (8: 5,008 triangles; 12: 6,908,
/// the 12-room home the scan-size targets are set against, 7,440 triangles
/// when they were set) and its 20 episodes.
fn setup(config: &TaskConfig, rooms: usize) -> (SceneContext, ObjectNavDataset) {
    let scene = generate_home(
        &HomeParams {
            rooms,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    let ctx = SceneContext::new(scene, config).unwrap();
    let mut rng = Pcg64Mcg::new(1);
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        "homeseek/home_000007.glb",
        20,
        &ObjectNavGenParams::default(),
        &mut rng,
    )
    .unwrap();
    d.resolve_goals().unwrap();
    (ctx, d)
}

/// A home furnished with Sweet Home 3D models and its episodes; `None`
/// when the catalogues are not installed. Without `textured`: the
/// benchmark's 8-room home (seed 7) from every model; with it, the
/// scan-like home: 12 rooms (seed 10) at full clutter from the mostly
/// textured models alone (526,380 of 605,466 triangles textured).
fn furnished(config: &TaskConfig, textured: bool) -> Option<(SceneContext, ObjectNavDataset)> {
    use homeseek_geometry::formats::sweethome3d::{DEFAULT_DIR, SweetHome3d};
    use homeseek_geometry::procgen::generate_furnished_home;
    use homeseek_geometry::procgen::library::{MOSTLY_TEXTURED, TexturedModels};
    let library = SweetHome3d::open_dir(DEFAULT_DIR.as_ref()).ok()?;
    let scene = if textured {
        let params = HomeParams {
            rooms: 12,
            clutter: 1.0,
            ..HomeParams::default()
        };
        let library = TexturedModels::new(library, MOSTLY_TEXTURED).unwrap();
        generate_furnished_home(&params, 10, &library)
    } else {
        let params = HomeParams {
            rooms: 8,
            ..HomeParams::default()
        };
        generate_furnished_home(&params, 7, &library)
    }
    .unwrap();
    let id = format!("homeseek/{}.glb", scene.name);
    let ctx = SceneContext::new(scene, config).unwrap();
    let mut d = objectnav_dataset(
        &ctx.scene,
        &ctx.nav,
        &id,
        20,
        &ObjectNavGenParams::default(),
        &mut Pcg64Mcg::new(1),
    )
    .unwrap();
    d.resolve_goals().unwrap();
    Some((ctx, d))
}

/// An episode whose goal has exactly `n` view points (random navigable points).
fn with_view_points(ctx: &SceneContext, base: &ObjectNavEpisode, n: usize) -> ObjectNavEpisode {
    let mut e = base.clone();
    let mut rng = Pcg64Mcg::new(n as u128);
    let vp = e.goals[0].view_points[0].clone();
    e.goals.truncate(1);
    e.goals[0].view_points = (0..n)
        .map(|_| {
            let p = ctx
                .nav
                .random_navigable_point(&mut rng, None)
                .unwrap()
                .point;
            let mut v = vp.clone();
            v.agent_state.position = [p.x, p.y, p.z];
            v
        })
        .collect();
    e
}

/// Steps `iters` random non-STOP actions, resetting when an episode ends.
fn run(
    env: &mut ObjectNavEnv<'_>,
    episodes: &[ObjectNavEpisode],
    iters: u64,
    seed: u128,
) -> Duration {
    let mut rng = Pcg64Mcg::new(seed);
    let mut k = 0;
    env.reset(&episodes[0]).unwrap();
    let t0 = std::time::Instant::now();
    for _ in 0..iters {
        if env.done() {
            k = (k + 1) % episodes.len();
            env.reset(&episodes[k]).unwrap();
        }
        let id = 1 + rng.next_u32() % 3; // forward, left, right
        black_box(env.step_id(id).unwrap());
    }
    t0.elapsed()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("env");
    g.sample_size(10).measurement_time(Duration::from_secs(6));
    let rgbd = TaskConfig::objectnav().with_resolution(128, 128);
    let (ctx, d) = setup(&rgbd, 8);
    let mut env = ObjectNavEnv::new(&ctx, rgbd.clone()).unwrap();
    g.bench_function("objectnav_step_rgbd_128", |b| {
        b.iter_custom(|iters| run(&mut env, &d.episodes, iters, 1))
    });
    // The 12-room home: the baseline a scan-sized home's step is held to
    // (within 2x of the 12-room home's).
    {
        let (ctx12, d12) = setup(&rgbd, 12);
        eprintln!(
            "12-room home: {} triangles",
            ctx12.scene.mesh.num_triangles()
        );
        let mut env = ObjectNavEnv::new(&ctx12, rgbd.clone()).unwrap();
        g.bench_function("objectnav_step_rgbd_128_12_rooms", |b| {
            b.iter_custom(|iters| run(&mut env, &d12.episodes, iters, 1))
        });
    }
    // The same home at a scan's size: every triangle split into 256 (the
    // same surfaces and episodes in 256x the triangles).
    let dense = ctx
        .scene
        .subdivided()
        .subdivided()
        .subdivided()
        .subdivided();
    eprintln!("dense home: {} triangles", dense.mesh.num_triangles());
    let dense_ctx = SceneContext::new(dense, &rgbd).unwrap();
    let mut env = ObjectNavEnv::new(&dense_ctx, rgbd.clone()).unwrap();
    g.bench_function("objectnav_step_rgbd_128_subdivided_256x", |b| {
        b.iter_custom(|iters| run(&mut env, &d.episodes, iters, 1))
    });
    drop(env);
    drop(dense_ctx);
    // The homes furnished with Debian's Sweet Home 3D models, when
    // installed: real scenes at several hundred thousand triangles, the
    // second textured on most of them.
    for (textured, name) in [
        (false, "objectnav_step_rgbd_128_furnished"),
        (true, "objectnav_step_rgbd_128_furnished_textured"),
    ] {
        let Some((fctx, fd)) = furnished(&rgbd, textured) else {
            eprintln!("{name} SKIPPED: apt-get install sweethome3d-furniture");
            continue;
        };
        eprintln!("{name}: {} triangles", fctx.scene.mesh.num_triangles());
        let mut env = ObjectNavEnv::new(&fctx, rgbd.clone()).unwrap();
        g.bench_function(name, |b| {
            b.iter_custom(|iters| run(&mut env, &fd.episodes, iters, 1))
        });
        if !textured {
            continue;
        }
        // The same with levels of detail at 1 and 2 pixels.
        for px in [1.0f32, 2.0] {
            let mut config = rgbd.clone();
            config.sensor.level_of_detail_px = Some(px);
            let mut env = ObjectNavEnv::new(&fctx, config).unwrap();
            g.bench_function(format!("{name}_lod_{px}px"), |b| {
                b.iter_custom(|iters| run(&mut env, &fd.episodes, iters, 1))
            });
        }
    }
    let mut blind = TaskConfig::objectnav();
    blind.sensor.rgb = false;
    blind.sensor.depth = false;
    let mut env = ObjectNavEnv::new(&ctx, blind).unwrap();
    g.bench_function("objectnav_step_no_sensors", |b| {
        b.iter_custom(|iters| run(&mut env, &d.episodes, iters, 2))
    });
    for n in [5usize, 500] {
        let eps: Vec<_> = d
            .episodes
            .iter()
            .map(|e| with_view_points(&ctx, e, n))
            .collect();
        g.bench_function(format!("objectnav_step_no_sensors_{n}_view_points"), |b| {
            b.iter_custom(|iters| run(&mut env, &eps, iters, 3))
        });
    }
    // Pick-and-Place with RGB-D: physics ticks every step, and the frame
    // shows the objects where physics has them.
    let pp = TaskConfig::pickplace().with_resolution(128, 128);
    let scene = generate_home(
        &HomeParams {
            rooms: 8,
            ..HomeParams::default()
        },
        7,
    )
    .unwrap();
    let pctx = SceneContext::new(scene, &pp).unwrap();
    let mut rng = Pcg64Mcg::new(4);
    let pd = pickplace_dataset(
        &pctx.scene,
        &pctx.nav,
        "homeseek/home_000007.glb",
        10,
        &PickPlaceGenParams::default(),
        &mut rng,
    )
    .unwrap();
    let mut env = PickPlaceEnv::new(&pctx, pp).unwrap();
    g.bench_function("pickplace_step_rgbd_128", |b| {
        b.iter_custom(|iters| {
            let mut rng = Pcg64Mcg::new(5);
            let mut k = 0;
            env.reset(&pd.episodes[0]).unwrap();
            let t0 = std::time::Instant::now();
            for _ in 0..iters {
                if env.done() {
                    k = (k + 1) % pd.episodes.len();
                    env.reset(&pd.episodes[k]).unwrap();
                }
                // Forward, back, turns.
                let a = [
                    Action::MoveForward,
                    Action::MoveBackward,
                    Action::TurnLeft,
                    Action::TurnRight,
                ][(rng.next_u32() % 4) as usize];
                black_box(env.step(a).unwrap());
            }
            t0.elapsed()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
