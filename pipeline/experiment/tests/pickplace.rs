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
