//! A tiny experiment run through `homeseek-experiment` alone: no CLI, no
//! files. The results are typed, complete and consistent with each other,
//! the observer sees every stage begin and end, the artefacts round-trip,
//! and a second run is identical.

use std::collections::BTreeMap;
use std::sync::Mutex;

use homeseek_experiment::{
    ARTEFACT_SCHEMA, Event, ExperimentConfig, Method, RunMetrics, Source, Split, Stage,
    demo_trajectory, evaluate_episode, run, sampling_stream,
};
use homeseek_learn::Trainer;
use homeseek_tasks::{ObjectNavDataset, ObjectNavEnv, SceneContext};

const TINY: &str = homeseek_experiment::Preset::Tiny.text();

/// What the observer saw: per stage (by its label) begins, units, ends,
/// epochs; and the notes.
#[derive(Default)]
struct Seen {
    stages: BTreeMap<String, [u64; 5]>,
    notes: Vec<String>,
}

#[test]
fn a_tiny_experiment_through_the_library() {
    let config = ExperimentConfig::from_toml(TINY, "tiny.toml").unwrap();
    let seen = Mutex::new(Seen::default());
    let observer = |e: Event<'_>| {
        let mut s = seen.lock().unwrap();
        let mut at = |stage: Stage, k: usize, by: u64| {
            s.stages.entry(stage.to_string()).or_default()[k] += by;
        };
        match e {
            Event::Begin { stage, total } => {
                at(stage, 0, 1);
                at(stage, 4, total);
            }
            Event::Advance { stage } => at(stage, 1, 1),
            Event::End { stage } => at(stage, 2, 1),
            Event::Epoch { stage, loss, .. } => {
                assert!(loss.is_finite());
                at(stage, 3, 1)
            }
            Event::Note(line) => s.notes.push(line.to_string()),
        }
    };
    let r = run(&config, &observer).unwrap();

    // Every stage began once, advanced to its total and ended.
    let seen = seen.into_inner().unwrap();
    for (stage, [begun, units, ended, _, total]) in &seen.stages {
        assert_eq!((*begun, *ended), (1, 1), "{stage}");
        assert_eq!(units, total, "{stage}");
    }
    for stage in [
        "train homes",
        "val homes",
        "select homes",
        "homes demonstrated",
        "training IL-SP",
        "training IL-EX",
        "evaluating (4 methods)",
        "training the blind imitator",
        "training IL-EX (50% of the data)",
        "evaluating the sweep (50% of the data)",
    ] {
        assert!(seen.stages.contains_key(stage), "no stage {stage:?}");
    }
    assert_eq!(
        seen.stages["training IL-SP"][3], 2,
        "an epoch event per epoch"
    );
    assert_eq!(seen.stages["evaluating (4 methods)"][4], 4);
    assert_eq!(seen.notes, r.log, "the log is the notes");

    // The table: two unseen homes of two episodes each, every method.
    let m = &r.metrics;
    assert_eq!(m.homeseek_schema, ARTEFACT_SCHEMA);
    for (method, a) in m.table.iter() {
        assert_eq!(a.episodes, 4, "{method:?}");
        assert!((0.0..=1.0).contains(&a.success) && (0.0..=1.0).contains(&a.spl));
        let f: f64 = m.actions[method].iter().sum();
        assert!(
            (f - 1.0).abs() < 1e-9,
            "{method:?} action fractions sum to {f}"
        );
    }
    assert_eq!(m.table[Method::ShortestPathDemonstrator].success, 1.0);
    // The table is the mean of the per-episode records.
    assert_eq!(m.episodes.len(), 4);
    for method in Method::ALL {
        let mean = m
            .episodes
            .iter()
            .map(|e| f64::from(e.methods[method].success))
            .sum::<f64>()
            / 4.0;
        assert_eq!(mean, m.table[method].success, "{method:?}");
    }
    // Shortest paths are matched to the explorer's steps.
    let d = &m.demonstrations;
    assert_eq!(d.explorer.episodes, 3);
    assert!(d.shortest_path.steps >= d.explorer.steps);
    // Selection every epoch; the chosen epoch is on the curve.
    for s in Source::ALL {
        let sel = &m.selection[s];
        assert_eq!(
            sel.curve.iter().map(|p| p.epoch).collect::<Vec<_>>(),
            [1, 2]
        );
        assert!(sel.curve.iter().any(|p| p.epoch == sel.chosen_epoch));
    }
    // The sweep: the half set, then the whole set.
    assert_eq!(m.sweep.len(), 2);
    assert_eq!(m.sweep[0].explorer.episodes, 2);
    assert_eq!(m.sweep[1].fraction, 1.0);
    assert_eq!(m.sweep[1].il_explorer, m.table.il_explorer);
    assert_eq!(m.trajectories.len(), 2);
    assert_eq!(r.maps.len(), 2);

    // Homes and datasets of every split.
    let count = |s: Split| r.homes.iter().filter(|(h, _)| *h == s).count();
    assert_eq!(
        [count(Split::Train), count(Split::Val), count(Split::Select)],
        [1, 2, 1]
    );
    assert_eq!(r.splits(), [Split::Train, Split::Val, Split::Select]);
    assert_eq!(r.datasets.len(), 4);

    // The artefacts round-trip through their files' text.
    let again = RunMetrics::from_json(&m.to_json(), "metrics.json").unwrap();
    assert_eq!(&again, m);
    let toml = r.config.to_toml().unwrap();
    assert_eq!(
        ExperimentConfig::from_toml(&toml, "config.toml").unwrap(),
        config
    );

    // The saved checkpoint plays an unseen episode as it did in the run.
    let policy = Trainer::load_policy(&r.checkpoints[Source::Explorer]).unwrap();
    let val = r
        .datasets
        .iter()
        .find(|d| d.split == Split::Val)
        .expect("a val dataset");
    let scene = r
        .homes
        .iter()
        .find(|(s, h)| *s == Split::Val && h.name == val.scene)
        .map(|(_, h)| h.clone())
        .unwrap();
    let bytes = val.dataset.to_json_gz();
    let mut dataset = ObjectNavDataset::from_json_gz(&bytes, "val").unwrap();
    dataset.resolve_goals().unwrap();
    let ctx = SceneContext::new(scene, &config.task_config()).unwrap();
    let mut env = ObjectNavEnv::new(&ctx, config.task_config()).unwrap();
    let e = &dataset.episodes[0];
    let mut rng = sampling_stream();
    let replayed = evaluate_episode(&mut env, &policy, e, Some(&mut rng)).unwrap();
    let record = m
        .episodes
        .iter()
        .find(|x| x.episode == e.episode_id && x.scene == e.scene_id)
        .expect("the episode's record");
    assert_eq!(replayed.record(), record.methods[Method::IlExplorer]);

    // An evaluation episode is no demonstration: rendering one as such is
    // an error naming the episode.
    let err = demo_trajectory(&mut env, e, policy.config()).unwrap_err();
    assert!(err.to_string().contains(&e.episode_id), "{err}");

    // Deterministic: the same config gives the same results.
    let second = run(&config, &homeseek_experiment::Silent).unwrap();
    assert_eq!(&second.metrics, m);
    assert_eq!(
        second.checkpoints[Source::ShortestPath].tensors,
        r.checkpoints[Source::ShortestPath].tensors
    );
}

#[test]
fn a_bad_config_fails_before_anything_runs() {
    let mut config = ExperimentConfig::from_toml(TINY, "tiny.toml").unwrap();
    config.image_size = 4;
    let began = Mutex::new(0);
    let observer = |e: Event<'_>| {
        if matches!(e, Event::Begin { .. }) {
            *began.lock().unwrap() += 1;
        }
    };
    let e = run(&config, &observer).err().expect("an invalid config");
    assert!(e.to_string().contains("image_size"), "{e}");
    assert_eq!(*began.lock().unwrap(), 0);
}

#[test]
fn artefacts_refuse_newer_schemas_and_name_missing_keys() {
    let newer = format!("{{\"homeseek_schema\": {}}}", ARTEFACT_SCHEMA + 1);
    let e = RunMetrics::from_json(&newer, "runs/a/metrics.json").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("runs/a/metrics.json: written by a newer homeseek"),
        "{e}"
    );
    // A renamed key is an error naming the file and the key, never a NaN.
    let e = RunMetrics::from_json("{\"tabel\": {}}", "m.json").unwrap_err();
    assert!(e.to_string().contains("missing field `table`"), "{e}");
    let e = RunMetrics::from_json("not json", "m.json").unwrap_err();
    assert!(e.to_string().starts_with("m.json: "), "{e}");
    // The cause is printed once: the message holds it, and no source repeats it.
    assert!(std::error::Error::source(&e).is_none());
    // A trainer that cannot train is a config error before anything runs,
    // naming the config and the field, its cause printed once.
    let mut config = ExperimentConfig::from_toml(TINY, "tiny.toml").unwrap();
    config.trainer.chunk = 0;
    let e = run(&config, &homeseek_experiment::Silent)
        .err()
        .expect("a trainer that cannot train");
    assert!(e.to_string().starts_with("tiny: trainer: "), "{e}");
    let mut chain = vec![e.to_string()];
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        chain.push(c.to_string());
        cause = c.source();
    }
    for (k, a) in chain.iter().enumerate() {
        for b in &chain[k + 1..] {
            assert!(!a.contains(b.as_str()), "{a:?} repeats {b:?}");
        }
    }
}

#[test]
fn several_seeds_pair_the_imitators_on_the_same_episodes() {
    let mut config = ExperimentConfig::from_toml(TINY, "tiny.toml").unwrap();
    config.sweep.clear();
    config.seeds = vec![3, 4];
    config.sample_actions = false;
    config.secondary_mode = true;
    config.trainer.lr_decay = true;
    config.trainer.chunk = 128;
    let labels = Mutex::new(Vec::new());
    let observer = |e: Event<'_>| {
        if let Event::Begin { stage, .. } = e {
            labels.lock().unwrap().push(stage.to_string());
        }
    };
    let r = run(&config, &observer).unwrap();
    let labels = labels.into_inner().unwrap();
    for l in [
        "training IL-SP (seed 4)",
        "training IL-EX (seed 4)",
        "evaluating seed 4 (greedy)",
        "evaluating seed 3 (sampled)",
        "evaluating seed 4 (sampled)",
    ] {
        assert!(
            labels.iter().any(|x| x == l),
            "no stage {l:?} in {labels:?}"
        );
    }
    let m = &r.metrics;
    assert_eq!(m.seeds.iter().map(|s| s.seed).collect::<Vec<_>>(), [3, 4]);
    // The first seed's successes are the per-episode records'.
    for (k, e) in m.episodes.iter().enumerate() {
        let first = &m.seeds[0].success;
        assert_eq!(
            first.explorer[k],
            f64::from(e.methods[Method::IlExplorer].success)
        );
        assert_eq!(
            first.shortest_path[k],
            f64::from(e.methods[Method::IlShortestPath].success)
        );
    }
    // The imitators' rows average over both seeds' plays of the 4 episodes.
    assert_eq!(m.table[Method::IlExplorer].episodes, 8);
    assert_eq!(m.table[Method::ExplorerDemonstrator].episodes, 4);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let both: Vec<f64> = m
        .seeds
        .iter()
        .flat_map(|s| s.success.explorer.clone())
        .collect();
    assert!((m.table[Method::IlExplorer].success - mean(&both)).abs() < 1e-12);
    // The comparison is the one the seeds' outcomes give.
    let cmp = m.comparison.as_ref().expect("a comparison");
    let homes: Vec<&str> = m.episodes.iter().map(|e| e.scene.as_str()).collect();
    let outcomes: Vec<_> = m
        .seeds
        .iter()
        .map(|s| {
            (
                s.seed,
                s.success.explorer.clone(),
                s.success.shortest_path.clone(),
            )
        })
        .collect();
    let again = homeseek_experiment::PairedComparison::of(
        &homes,
        &outcomes,
        0.95,
        homeseek_experiment::BOOTSTRAP_RESAMPLES,
        homeseek_experiment::BOOTSTRAP_SEED,
    )
    .unwrap();
    assert_eq!(&again, cmp);
    assert_eq!((cmp.homes, cmp.episodes, cmp.seeds.len()), (2, 4, 2));
    assert!(cmp.interval[0] <= cmp.difference && cmp.difference <= cmp.interval[1]);
    // The secondary mode samples, every seed on the same episodes.
    let sec = m.secondary.as_ref().expect("a secondary mode");
    assert!(sec.sampled);
    assert_eq!(sec.seeds.len(), 2);
    assert_eq!(sec.aggregate.explorer.episodes, 8);
    assert_eq!(sec.comparison.episodes, 4);
    // The second seed's checkpoint plays its episodes as it did in the run.
    assert_eq!(r.seed_checkpoints.len(), 1);
    let (seed, ck) = &r.seed_checkpoints[0];
    assert_eq!(*seed, 4);
    let policy = Trainer::load_policy(&ck[Source::ShortestPath]).unwrap();
    let mut k = 0;
    for d in r.datasets.iter().filter(|d| d.split == Split::Val) {
        let scene = r
            .homes
            .iter()
            .find(|(s, h)| *s == Split::Val && h.name == d.scene)
            .map(|(_, h)| h.clone())
            .unwrap();
        let mut dataset = ObjectNavDataset::from_json_gz(&d.dataset.to_json_gz(), "val").unwrap();
        dataset.resolve_goals().unwrap();
        let ctx = SceneContext::new(scene, &config.task_config()).unwrap();
        let mut env = ObjectNavEnv::new(&ctx, config.task_config()).unwrap();
        for e in &dataset.episodes {
            let played = evaluate_episode(&mut env, &policy, e, None).unwrap();
            assert_eq!(
                f64::from(played.metrics.success),
                m.seeds[1].success.shortest_path[k],
                "{}",
                e.episode_id
            );
            k += 1;
        }
    }
    assert_eq!(k, 4);
    // The report states the statistics and the secondary mode; the
    // metrics round-trip.
    let report = homeseek_experiment::run_report(&config, m);
    assert!(
        report.contains("## Statistics") && report.contains("(secondary)"),
        "{report}"
    );
    assert!(report.contains("act greedily (argmax)"));
    // Every unseen episode's difficulty is measured and the report splits
    // success by it.
    assert!(m.episodes.iter().all(|e| e.difficulty.is_some()));
    assert!(
        report.contains("## Difficulty of the unseen episodes"),
        "{report}"
    );
    assert!(report.contains("| start sees a goal |"), "{report}");
    // The difficulty baselines played every unseen episode; the blind
    // imitator's checkpoint sees nothing but GPS, compass, goal and action.
    let b = m.baselines.as_ref().expect("baselines");
    assert_eq!(
        (b.blind_imitator.episodes, b.random_walker.episodes),
        (4, 4)
    );
    assert!(m.episodes.iter().all(|e| e.baselines.is_some()));
    let mean_walker = m
        .episodes
        .iter()
        .map(|e| f64::from(e.baselines.as_ref().unwrap().random_walker.success))
        .sum::<f64>()
        / 4.0;
    assert_eq!(mean_walker, b.random_walker.success);
    let blind = Trainer::load_policy(&r.blind_checkpoint).unwrap();
    let bc = blind.config();
    assert!(!bc.rgb && !bc.depth && !bc.semantic_mask && bc.gps && bc.compass);
    assert!(
        report.contains("| blind imitator (baseline) | 4 |"),
        "{report}"
    );
    assert!(report.contains("difficulty baselines"), "{report}");
    assert!(
        report.contains("### The explorer beside the paper's humans"),
        "{report}"
    );
    // Markdown: no line starts with spaces (it would read as code).
    assert!(report.lines().all(|l| !l.starts_with(' ')), "{report}");
    assert_eq!(
        &RunMetrics::from_json(&m.to_json(), "metrics.json").unwrap(),
        m
    );
    let toml = r.config.to_toml().unwrap();
    assert!(toml.contains("lr_decay = true"), "{toml}");
    assert_eq!(
        ExperimentConfig::from_toml(&toml, "config.toml").unwrap(),
        config
    );
}

#[test]
fn episode_filters_hold_on_every_episode_and_only_successes_are_imitated() {
    let mut config = ExperimentConfig::from_toml(TINY, "tiny.toml").unwrap();
    config.sweep.clear();
    config.episode_filter = homeseek_experiment::EpisodeFilter {
        min_geodesic: 2.5,
        search_only: true,
    };
    config.successful_demos_only = true;
    // The explorer that knows only what it has observed demonstrates.
    config.explorer = homeseek_experiment::ExplorerKind::Imitable;
    let toml = config.to_toml().unwrap();
    assert!(toml.contains("explorer = \"imitable\""), "{toml}");
    assert_eq!(ExperimentConfig::from_toml(&toml, "c").unwrap(), config);
    let r = run(&config, &homeseek_experiment::Silent).unwrap();
    let m = &r.metrics;
    // The unseen episodes as measured in the run.
    for e in &m.episodes {
        let d = e.difficulty.as_ref().unwrap();
        assert!(d.geodesic_distance >= 2.5 && !d.visible_from_start, "{d:?}");
    }
    // Every split's episodes, measured again from the files' datasets.
    let mut checked = 0;
    for d in &r.datasets {
        let scene = r
            .homes
            .iter()
            .find(|(s, h)| *s == d.split && h.name == d.scene)
            .map(|(_, h)| h.clone())
            .unwrap();
        let ctx = SceneContext::new(scene, &config.blind_task_config()).unwrap();
        let mut env = ObjectNavEnv::new(&ctx, config.blind_task_config()).unwrap();
        let mut ids = std::collections::BTreeSet::new();
        for e in &d.dataset.episodes {
            let diff = homeseek_tasks::Difficulty::measure(
                &mut env,
                e,
                &homeseek_tasks::Explorer::default(),
            )
            .unwrap();
            assert!(
                config.episode_filter.passes(&diff),
                "{} {}: {diff:?}",
                d.scene,
                e.episode_id
            );
            assert!(ids.insert(e.episode_id.clone()), "episode ids are unique");
            checked += 1;
        }
    }
    assert!(checked >= 4 + 2 + 15, "{checked} episodes checked");
    // Only the explorer's successes were imitated.
    assert_eq!(m.demonstrations.explorer.aggregate.success, 1.0);
    assert_eq!(m.demonstrations.explorer.episodes, 3);
    // A filter no home can meet is an error naming the home.
    config.episode_filter.min_geodesic = 29.0;
    let e = run(&config, &homeseek_experiment::Silent).err().unwrap();
    assert!(
        e.to_string().contains("episode filter") && e.to_string().contains("homeseek/"),
        "{e}"
    );
}
