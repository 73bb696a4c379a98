//! The explorers show the paper's human statistics: longer episodes,
//! higher coverage and lower SPL than shortest paths, success above 85%;
//! the imitable explorer knows only what it has observed and matches the
//! people's success and SPL on episodes that need search.

use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::*;
use rand_pcg::Pcg64Mcg;

#[test]
fn the_explorer_searches_like_a_person() {
    let mut cfg = TaskConfig::objectnav();
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    let explorer = Explorer::default();
    let (mut n, mut ex_ok, mut sp_ok) = (0, 0, 0);
    let mut sums = [[0.0f64; 6]; 2]; // [steps, spl, occupancy, sight, spins, peeks]
    for (seed, rooms) in [(11u64, 6usize), (12, 8), (13, 7), (14, 9), (15, 6)] {
        let scene = generate_home(
            &HomeParams {
                rooms,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let ctx = SceneContext::new(scene, &cfg).unwrap();
        let mut rng = Pcg64Mcg::new(seed as u128);
        let mut d = objectnav_dataset(
            &ctx.scene,
            &ctx.nav,
            "homeseek/h.glb",
            12,
            &ObjectNavGenParams::default(),
            &mut rng,
        )
        .unwrap();
        d.resolve_goals().unwrap();
        let mut env = ObjectNavEnv::new(&ctx, cfg.clone()).unwrap();
        for e in &d.episodes {
            n += 1;
            let sp = shortest_path_demo(&mut env, e).unwrap();
            let ex = explorer.demonstrate(&mut env, e).unwrap();
            sp_ok += (sp.metrics.success > 0.5) as usize;
            ex_ok += (ex.metrics.success > 0.5) as usize;
            for (k, demo) in [&sp, &ex].into_iter().enumerate() {
                let m = &demo.metrics;
                let v = [
                    m.steps as f64,
                    m.spl as f64,
                    m.occupancy_coverage as f64,
                    m.sight_coverage as f64,
                    spins(demo.episode.reference_replay.as_deref().unwrap()) as f64,
                    m.peeks as f64,
                ];
                for (s, x) in sums[k].iter_mut().zip(v) {
                    *s += x;
                }
            }
            // It ends with STOP, or ran out of steps.
            let replay = ex.episode.reference_replay.unwrap();
            assert!(replay.last().unwrap().action == "STOP" || ex.metrics.steps == 500);
            assert_eq!(replay.len() as u32, ex.metrics.steps + 1);
        }
    }
    let mean = |k: usize| sums[k].map(|s| s / n as f64);
    let (sp, ex) = (mean(0), mean(1));
    println!("episodes {n}: success shortest {sp_ok}, explorer {ex_ok}");
    println!(
        "[steps, spl, occupancy, sight, spins, peeks]\n shortest {sp:.3?}\n explorer {ex:.3?}"
    );
    assert_eq!(sp_ok, n);
    assert!(ex_ok * 100 >= n * 85, "explorer success {ex_ok}/{n}");
    assert!(ex[0] > sp[0], "longer episodes");
    assert!(ex[1] < sp[1], "lower SPL");
    assert!(ex[2] > sp[2], "higher occupancy coverage");
    assert!(ex[3] > sp[3], "higher sight coverage");
    assert!(ex[4] > sp[4], "more looks all round on the spot");
}

/// Runs of at least 8 turns on the spot (240° with 30° turns) in a replay.
fn spins(replay: &[ReplayStep]) -> usize {
    let mut run = 0;
    let mut spins = 0;
    for step in replay {
        if step.action == "TURN_LEFT" || step.action == "TURN_RIGHT" {
            run += 1;
            if run == 8 {
                spins += 1;
            }
        } else {
            run = 0;
        }
    }
    spins
}

/// The imitable explorer acts on what it has observed only: in a home whose
/// map differs wherever it never looked, it plays every episode the same
/// way, action for action and pose for pose, while the map-based explorer
/// (which plans over the whole navmesh) does not.
#[test]
fn the_imitable_explorer_reads_nothing_it_has_not_observed() {
    let mut cfg = TaskConfig::objectnav();
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    let imitable = ImitableExplorer::default();
    let (mut episodes, mut map_based_changed, mut successes) = (0, 0, 0);
    for (seed, rooms) in [(21u64, 8usize), (22, 10), (23, 12)] {
        let scene = generate_home(
            &HomeParams {
                rooms,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let ctx = SceneContext::new(scene.clone(), &cfg).unwrap();
        let mut rng = Pcg64Mcg::new(seed as u128);
        let mut d = objectnav_dataset(
            &ctx.scene,
            &ctx.nav,
            "homeseek/h.glb",
            6,
            &ObjectNavGenParams::default(),
            &mut rng,
        )
        .unwrap();
        d.resolve_goals().unwrap();
        let mut env = ObjectNavEnv::new(&ctx, cfg.clone()).unwrap();
        for e in &d.episodes {
            let first = imitable.run(&mut env, e).unwrap();
            let unobserved: Vec<usize> = (0..first.known.len())
                .filter(|&k| first.known[k] == Known::Unknown)
                .collect();
            assert!(!unobserved.is_empty(), "it saw the whole grid");
            // The same home, its map flipped wherever the explorer never looked.
            let mut other = SceneContext::new(scene.clone(), &cfg).unwrap();
            for &k in &unobserved {
                other.map.navigable[k] = !other.map.navigable[k];
            }
            let mut other_env = ObjectNavEnv::new(&other, cfg.clone()).unwrap();
            let again = imitable.run(&mut other_env, e).unwrap();
            assert_eq!(
                again.demonstration.episode.reference_replay,
                first.demonstration.episode.reference_replay,
                "home {seed} episode {}",
                e.episode_id
            );
            assert_eq!(again.known, first.known);
            episodes += 1;
            successes += usize::from(first.demonstration.metrics.success == 1.0);
            let a = Explorer::default().demonstrate(&mut env, e).unwrap();
            let b = Explorer::default().demonstrate(&mut other_env, e).unwrap();
            map_based_changed +=
                usize::from(a.episode.reference_replay != b.episode.reference_replay);
        }
    }
    println!(
        "{successes} of {episodes} imitable searches succeed; the map-based explorer changed {map_based_changed}"
    );
    assert!(
        map_based_changed > 0,
        "the test cannot tell an explorer that reads the whole map"
    );
    assert!(successes * 10 >= episodes * 7, "{successes} of {episodes}");
}

/// Calibrated to the paper's people: on episodes that need search (a
/// geodesic of 3 m or more, no goal in sight on a full turn at the start)
/// in homes of 10-12 rooms, the imitable explorer succeeds about as often
/// as they did (88.9% in unseen homes), with about their SPL (0.40), and
/// glances into rooms rather than spinning in every one.
#[test]
fn the_imitable_explorer_is_calibrated_to_the_papers_people() {
    let mut config = TaskConfig::objectnav();
    config.sensor.rgb = false;
    config.sensor.depth = false;
    let explorer = ImitableExplorer::default();
    let sight = Explorer::default();
    let per_home = 5;
    // [success, spl, sight coverage, panoramic, steps, exhaustive, peeks,
    // beeline, the three coverages as Habitat-Web counts them]
    let (mut n, mut sums) = (0usize, [0.0f64; 11]);
    for seed in 0..16u64 {
        let params = HomeParams {
            rooms: 10 + (seed % 3) as usize,
            ..HomeParams::default()
        };
        let ctx = SceneContext::new(generate_home(&params, 500 + seed).unwrap(), &config).unwrap();
        let mut rng = Pcg64Mcg::new(seed as u128 + 7);
        let mut d = objectnav_dataset(
            &ctx.scene,
            &ctx.nav,
            "homeseek/h.glb",
            per_home * 4,
            &ObjectNavGenParams::default(),
            &mut rng,
        )
        .unwrap();
        d.resolve_goals().unwrap();
        let mut env = ObjectNavEnv::new(&ctx, config.clone()).unwrap();
        let mut played = 0;
        for e in &d.episodes {
            if played == per_home {
                break;
            }
            let difficulty = Difficulty::measure(&mut env, e, &sight).unwrap();
            if difficulty.geodesic_distance < 3.0 || difficulty.visible_from_start {
                continue;
            }
            played += 1;
            let m = explorer.demonstrate(&mut env, e).unwrap().metrics;
            let v = [
                f64::from(m.success),
                f64::from(m.spl),
                f64::from(m.sight_coverage),
                f64::from(u8::from(m.panoramic_turns > 0)),
                f64::from(m.steps),
                f64::from(u8::from(m.exhaustive_search)),
                f64::from(u8::from(m.strict_peeks > 0)),
                f64::from(u8::from(m.success > 0.5 && m.beeline > 0.5)),
                f64::from(m.habitat_sight_coverage),
                f64::from(u8::from(m.habitat_exhaustive_search)),
                f64::from(m.habitat_occupancy_coverage),
            ];
            for (s, x) in sums.iter_mut().zip(v) {
                *s += x;
            }
            n += 1;
        }
    }
    let [
        success,
        spl,
        sight_coverage,
        panoramic,
        steps,
        exhaustive,
        peeks,
        beeline,
        habitat_sight,
        habitat_exhaustive,
        habitat_occupancy,
    ] = sums.map(|s| s / n as f64);
    println!(
        "{n} search episodes: success {:.1}% (people 88.9%), SPL {spl:.2} (0.40), sight coverage {sight_coverage:.2} (0.70), exhaustive search {:.1}% (52.1%), peeks {:.1}% (13.8%), panoramic turns {:.1}% (5.1%), beelines {:.1}% (23.6%), {steps:.0} steps; as Habitat-Web counts them: sight coverage {habitat_sight:.2} (0.70), exhaustive search {:.1}% (52.1%), occupancy coverage {:.1}% (17.9%)",
        100.0 * success,
        100.0 * exhaustive,
        100.0 * peeks,
        100.0 * panoramic,
        100.0 * beeline,
        100.0 * habitat_exhaustive,
        100.0 * habitat_occupancy,
    );
    assert_eq!(n, 80, "too few search episodes");
    assert!(success >= 0.85, "success {success:.3}");
    assert!((spl - 0.40).abs() <= 0.1, "SPL {spl:.3}");
    // Habitat-Web's count: left and right on the spot, seeing more. A
    // glance one way into each new room makes few; a spin none.
    assert!(panoramic <= 0.15, "panoramic turns in {panoramic:.3}");
    // Read off Habitat's drawn map, the same views count for more.
    assert!(
        habitat_sight > sight_coverage && habitat_exhaustive >= exhaustive,
        "as Habitat-Web counts them: {habitat_sight:.3}, {habitat_exhaustive:.3}"
    );
}

/// Homes of two storeys: the imitable explorer climbs or descends the
/// stairs to goals that are only on the other storey, knowing only what it
/// has seen (its map has a layer per storey, and flipping every cell it
/// never saw, on either storey, changes nothing it does), and what it saw
/// of the other storey is in that storey's layer.
#[test]
fn the_imitable_explorer_searches_across_storeys() {
    let mut cfg = TaskConfig::objectnav();
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    let imitable = ImitableExplorer::default();
    let (mut crossing, mut climbed, mut upper_seen) = (0, 0, 0);
    for seed in [31u64, 32, 33, 34] {
        let scene = generate_home(
            &HomeParams {
                rooms: 5,
                storeys: 2,
                ..HomeParams::default()
            },
            seed,
        )
        .unwrap();
        let upper = scene.levels[1].floor_y;
        let ctx = SceneContext::new(scene.clone(), &cfg).unwrap();
        assert_eq!(ctx.map.floors.len(), 2);
        let layer = ctx.map.size[0] * ctx.map.size[1];
        let mut rng = Pcg64Mcg::new(seed as u128);
        let mut d = objectnav_dataset(
            &ctx.scene,
            &ctx.nav,
            "homeseek/h.glb",
            30,
            &ObjectNavGenParams::default(),
            &mut rng,
        )
        .unwrap();
        d.resolve_goals().unwrap();
        let mut env = ObjectNavEnv::new(&ctx, cfg.clone()).unwrap();
        let mut flipped = SceneContext::new(scene.clone(), &cfg).unwrap();
        let storey = |y: f32| usize::from(y > upper - 0.5);
        for e in &d.episodes {
            let (start, _) = e.start().unwrap();
            let other = e
                .goals
                .iter()
                .flat_map(|g| g.view_points.iter())
                .all(|v| storey(v.agent_state.position[1]) != storey(start.y));
            if !other {
                continue;
            }
            crossing += 1;
            let first = imitable.run(&mut env, e).unwrap();
            let m = &first.demonstration.metrics;
            if m.success == 1.0 {
                climbed += 1;
                let end = first
                    .demonstration
                    .episode
                    .reference_replay
                    .as_ref()
                    .unwrap();
                let y = end.last().unwrap().agent_state.as_ref().unwrap().position[1];
                assert_ne!(storey(y), storey(start.y));
                upper_seen +=
                    usize::from((layer..2 * layer).any(|k| first.known[k] == Known::Floor));
            }
            let unseen: Vec<usize> = (0..first.known.len())
                .filter(|&k| first.known[k] == Known::Unknown)
                .collect();
            for &k in &unseen {
                flipped.map.navigable[k] = !flipped.map.navigable[k];
            }
            let again = imitable
                .run(&mut ObjectNavEnv::new(&flipped, cfg.clone()).unwrap(), e)
                .unwrap();
            assert_eq!(
                again.demonstration.episode.reference_replay,
                first.demonstration.episode.reference_replay,
                "home {seed} episode {}",
                e.episode_id
            );
            for &k in &unseen {
                flipped.map.navigable[k] = !flipped.map.navigable[k];
            }
        }
    }
    println!("{climbed} of {crossing} searches on the other storey succeed");
    assert!(crossing >= 8, "{crossing} episodes cross storeys");
    // Not yet calibrated across storeys (14 of 21 here, against 85% and
    // more on one storey): the 500-step budget runs out on the longer
    // searches.
    assert!(climbed * 10 >= crossing * 6, "{climbed} of {crossing}");
    assert_eq!(upper_seen, climbed);
}
