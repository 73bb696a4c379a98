//! The Pick-and-Place experiment through the library: the tiny preset runs
//! every stage and its results hold every artefact.

use homeseek_experiment::{
    ExperimentConfig, Method, PickPlaceRunMetrics, PickPlaceSplit, Preset, Silent, Task,
    pickplace_report, run_pickplace,
};
use homeseek_tasks::{PickPlaceEnv, TaskConfig, held_out_pair, held_out_phrasing};

#[test]
fn a_tiny_pickplace_run_writes_every_artefact() {
    let c = ExperimentConfig::preset_for(Task::PickPlace, Preset::Tiny).unwrap();
    let t = std::time::Instant::now();
    let r = run_pickplace(&c, &Silent).unwrap();
    println!(
        "tiny Pick-and-Place run: {:.0} s",
        t.elapsed().as_secs_f64()
    );
    for line in &r.log {
        println!("{line}");
    }
    let m = &r.metrics;
    // Every split, every method, some episodes.
    assert_eq!(m.splits.len(), 3);
    for s in &m.splits {
        for (method, a) in s.table.iter() {
            assert!(a.episodes > 0, "{:?} {method:?}", s.split);
        }
        // The shortest-path demonstrator solves every evaluation episode
        // (the splits keep only solvable ones).
        assert_eq!(s.table[Method::ShortestPathDemonstrator].success, 1.0);
    }
    assert!(m.demonstrations.explorer.episodes > 0);
    assert!(m.demonstrations.shortest_path.steps >= m.demonstrations.explorer.steps);
    // metrics.json round-trips; the report names every split.
    let back = PickPlaceRunMetrics::from_json(&m.to_json(), "metrics.json").unwrap();
    assert_eq!(&back, m);
    let report = pickplace_report(&c, m);
    for s in PickPlaceSplit::ALL {
        assert!(report.contains(s.label()), "{report}");
    }
    assert_eq!(r.maps.len(), c.val_homes as usize);
    assert!(!r.checkpoints.explorer.tensors.is_empty());
    // Datasets: the training demonstrations, the selection episodes and
    // each split's episodes, per home.
    let splits: std::collections::BTreeSet<_> = r.datasets.iter().map(|d| d.split).collect();
    for s in [
        "train",
        "select",
        "new_inits",
        "new_instructions",
        "new_homes",
    ] {
        assert!(splits.contains(s), "{splits:?}");
    }
    // The splits are disjoint as defined: no held-out pair or phrasing in
    // training, only held-out ones in new instructions.
    let category = |t: &str| {
        homeseek_geometry::ObjectCategory::from_name(&t.replace("homeseek/", "")).unwrap()
    };
    let phrasing = |e: &homeseek_tasks::PickPlaceEpisode| {
        let k = e.extra["info"]["phrasing"].as_u64().unwrap() as usize;
        let text = homeseek_tasks::instruction_text_with(
            category(&e.objects[0].object_template),
            category(&e.objects[1].object_template),
            k,
        );
        assert_eq!(text, e.instruction.instruction_text);
        k
    };
    for d in &r.datasets {
        for e in &d.dataset.episodes {
            let pair = held_out_pair(
                category(&e.objects[0].object_template),
                category(&e.objects[1].object_template),
            );
            let held = held_out_phrasing(phrasing(e));
            if d.split == "new_instructions" {
                assert!(pair && held, "{}", e.instruction.instruction_text);
            } else {
                assert!(
                    !pair && !held,
                    "{}: {}",
                    d.split,
                    e.instruction.instruction_text
                );
            }
        }
    }
    // Replaying every training demonstration reproduces its object poses.
    for d in r.datasets.iter().filter(|d| d.split == "train") {
        let (_, scene) = r.homes.iter().find(|(_, s)| s.name == d.scene).unwrap();
        let mut blind = TaskConfig::pickplace();
        blind.sensor.rgb = false;
        blind.sensor.depth = false;
        let ctx = homeseek_tasks::SceneContext::new(scene.clone(), &blind).unwrap();
        let mut env = PickPlaceEnv::new(&ctx, blind).unwrap();
        for e in &d.dataset.episodes {
            let report = homeseek_tasks::replay(&mut env, e, 1e-4).unwrap();
            assert!(
                report.first_divergence.is_none() && report.max_object_error < 1e-4,
                "{}: {:?}",
                e.episode_id,
                report.first_divergence
            );
        }
    }
}

/// Two training seeds and the secondary mode: every seed's imitators play
/// the same episodes, the first seed's exactly as a run of that seed
/// alone, and acting greedily in the secondary mode exactly as a greedy
/// run's primary; the table pools the seeds; each split pairs them on success and
/// on the object found and picked up; the report shows it all.
#[test]
fn seeds_and_the_secondary_mode_pair_the_imitators_on_the_same_episodes() {
    let one = ExperimentConfig::preset_for(Task::PickPlace, Preset::Tiny).unwrap();
    let mut two = one.clone();
    two.seeds = vec![one.trainer.seed, 7];
    two.secondary_mode = true;
    let mut greedy = one.clone();
    greedy.sample_actions = false;
    let (a, b, g) = (
        run_pickplace(&one, &Silent).unwrap(),
        run_pickplace(&two, &Silent).unwrap(),
        run_pickplace(&greedy, &Silent).unwrap(),
    );
    for ((alone, s), g) in a
        .metrics
        .splits
        .iter()
        .zip(&b.metrics.splits)
        .zip(&g.metrics.splits)
    {
        // The secondary mode replays the episodes the primary played: the
        // first seed acting greedily there is a greedy run's primary.
        let sec = &s.secondary.as_ref().unwrap().seeds[0].aggregate;
        assert_eq!(sec.shortest_path, g.table[Method::IlShortestPath]);
        assert_eq!(sec.explorer, g.table[Method::IlExplorer]);
        assert_eq!(s.seeds.len(), 2, "{:?}", s.split);
        let first = &s.seeds[0];
        assert_eq!(first.seed, one.trainer.seed);
        assert_eq!(
            first.aggregate.shortest_path,
            alone.table[Method::IlShortestPath]
        );
        assert_eq!(first.aggregate.explorer, alone.table[Method::IlExplorer]);
        // The demonstrators do not depend on the training seed.
        assert_eq!(
            s.table[Method::ExplorerDemonstrator],
            alone.table[Method::ExplorerDemonstrator]
        );
        // Pooled over the seeds: twice the episodes, the mean success.
        let n = alone.table[Method::IlExplorer].episodes;
        let pooled = &s.table[Method::IlExplorer];
        assert_eq!(pooled.episodes, 2 * n);
        let mean =
            (s.seeds[0].aggregate.explorer.found + s.seeds[1].aggregate.explorer.found) / 2.0;
        assert!((pooled.found - mean).abs() < 1e-12);
        // Paired on the split's episodes, one test per seed, counting what the rows count.
        let cmp = s.comparison.as_ref().unwrap();
        for (c, measure) in [(&cmp.found, 0), (&cmp.picked, 1), (&cmp.success, 2)] {
            assert_eq!((c.episodes, c.seeds.len()), (n, 2));
            for (t, row) in c.seeds.iter().zip(&s.seeds) {
                let share = |x: &homeseek_experiment::PickPlaceAggregate| {
                    [x.found, x.picked, x.success][measure] * n as f64
                };
                assert_eq!(t.seed, row.seed);
                assert_eq!(
                    t.explorer_successes as f64,
                    share(&row.aggregate.explorer).round()
                );
                assert_eq!(
                    t.shortest_path_successes as f64,
                    share(&row.aggregate.shortest_path).round()
                );
            }
        }
        // The other way round: greedy where the primary samples.
        let sec = s.secondary.as_ref().unwrap();
        assert_eq!(sec.sampled, !one.sample_actions);
        assert_eq!(
            (sec.seeds.len(), sec.aggregate.explorer.episodes),
            (2, 2 * n)
        );
        assert_eq!(sec.comparison.as_ref().unwrap().success.episodes, n);
    }
    let back = PickPlaceRunMetrics::from_json(&b.metrics.to_json(), "metrics.json").unwrap();
    assert_eq!(back, b.metrics);
    let report = pickplace_report(&two, &b.metrics);
    for text in [
        "2 training seeds",
        "## Each training seed",
        "| seed 7 |",
        "## The imitators acting greedily (secondary)",
        "| new homes | picked up |",
        "| 1 | 0: 1.000, 7: 1.000 | cannot tell: under 10 homes |",
    ] {
        assert!(report.contains(text), "{text}\n{report}");
    }
}
