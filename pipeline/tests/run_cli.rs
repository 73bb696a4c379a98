//! `homeseek run` end to end on a tiny experiment: every artefact exists and parses.

mod common;
use common::*;

/// The tiny preset: one training home, two unseen homes of two episodes.
const TINY: &str = homeseek_experiment::Preset::Tiny.text();

#[test]
fn a_tiny_run_writes_every_artefact() {
    let dir = temp_dir("run");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let runs = dir.join("runs");
    let (ok, out, err) = homeseek(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let table: serde_json::Value = serde_json::from_str(&out).unwrap();
    for row in [
        "il_shortest_path",
        "il_explorer",
        "shortest_path_demonstrator",
        "explorer_demonstrator",
    ] {
        let s = table[row]["success"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&s), "{row}");
        assert!(table[row]["spl"].as_f64().is_some());
        assert_eq!(table[row]["episodes"], 4);
    }
    assert_eq!(table["shortest_path_demonstrator"]["success"], 1.0);
    let run = runs.join("tiny");
    for f in ["config.toml", "metrics.json", "report.md", "log.txt"] {
        assert!(run.join(f).exists(), "{f}");
    }
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["episodes"].as_array().unwrap().len(), 4);
    // Every episode's actions add up to its steps.
    for e in metrics["episodes"].as_array().unwrap() {
        for row in ["il_explorer", "shortest_path_demonstrator"] {
            let n: u64 = e[row]["actions"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .sum();
            assert_eq!(n, e[row]["steps"].as_u64().unwrap(), "{row}");
        }
    }
    // Action fractions per method sum to 1; the demonstrations' table.
    for row in ["il_shortest_path", "explorer_demonstrator"] {
        let f: f64 = metrics["actions"][row]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .sum();
        assert!((f - 1.0).abs() < 1e-9, "{row}: {f}");
    }
    assert_eq!(
        metrics["demonstrations"]["shortest_path"]["aggregate"]["success"],
        1.0
    );
    // Checkpoint selection ran after each of the 2 epochs and chose one.
    for name in ["shortest_path", "explorer"] {
        let sel = &metrics["selection"][name];
        assert_eq!(sel["curve"].as_array().unwrap().len(), 2, "{name}");
        let chosen = sel["chosen_epoch"].as_u64().unwrap();
        assert!((1..=2).contains(&chosen));
    }
    // The sweep: half the explorer demonstrations (2 of 3), then the full set.
    let sweep = metrics["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 2);
    assert_eq!(sweep[0]["explorer"]["episodes"], 2);
    assert_eq!(sweep[1]["explorer"]["episodes"], 3);
    assert!(sweep[0]["shortest_path"]["steps"].as_u64() >= sweep[0]["explorer"]["steps"].as_u64());
    assert!((0.0..=1.0).contains(&sweep[0]["il_explorer"]["success"].as_f64().unwrap()));
    // A top-down map per unseen home, with four paths from the start.
    let traj = metrics["trajectories"].as_array().unwrap();
    assert_eq!(traj.len(), 2);
    let fig = run.join(traj[0]["figure"].as_str().unwrap());
    assert_eq!(&std::fs::read(&fig).unwrap()[1..4], b"PNG");
    for row in ["il_shortest_path", "explorer_demonstrator"] {
        assert!(
            traj[0]["paths"][row].as_array().unwrap().len() >= 2,
            "{row}"
        );
    }
    for name in ["shortest_path", "explorer"] {
        let ckpt = homeseek_learn::Checkpoint {
            tensors: std::fs::read(run.join(format!("checkpoints/{name}/policy.safetensors")))
                .unwrap(),
            meta: std::fs::read_to_string(run.join(format!("checkpoints/{name}/checkpoint.json")))
                .unwrap(),
        };
        let policy = homeseek_learn::Trainer::load_policy(&ckpt).unwrap();
        assert_eq!(policy.config().image_size, [16, 16]);
    }
    assert!(
        std::fs::read_to_string(run.join("report.md"))
            .unwrap()
            .contains("| IL on explorer demonstrations |")
    );
    let content = std::fs::read_dir(run.join("datasets/objectnav/val/content"))
        .unwrap()
        .count();
    assert_eq!(content, 2);
    // Every split of the run's datasets is complete: `eval` reads the run
    // folder as it is, with the run's own checkpoint and scenes.
    let s = |p: std::path::PathBuf| p.to_str().unwrap().to_string();
    let (ok, out, err) = homeseek(&[
        "eval",
        "--checkpoint",
        &s(run.join("checkpoints/explorer")),
        "--episodes",
        &s(run.join("datasets/objectnav")),
        "--split",
        "val",
        "--scenes",
        &s(run.join("scenes/val")),
        "--json",
    ]);
    assert!(ok, "{err}");
    let agg: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(agg["episodes"], 4);
    for split in ["train", "val", "select"] {
        let f = run.join(format!("datasets/objectnav/{split}/{split}.json.gz"));
        assert!(f.is_file(), "{}", f.display());
    }
    // The config copy parses back.
    let back = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(back.contains("name = \"tiny\""));

    // The report: Markdown and figures.
    let rep = dir.join("report");
    let (ok, _, err) = homeseek(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("| IL on explorer demonstrations |") && md.contains("0_tiny_success_spl.png")
    );
    for f in [
        "0_tiny_success_spl.png",
        "0_tiny_episode_lengths.png",
        "0_tiny_actions.png",
        "0_tiny_dataset_size.png",
    ] {
        let bytes = std::fs::read(rep.join(f)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{f}");
        // Each chart as SVG beside it.
        let svg = std::fs::read_to_string(rep.join(f).with_extension("svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("</text>"), "{f}");
    }
    assert!(md.contains("Training demonstrations:") && md.contains("| MOVE_FORWARD |"));
    assert!(md.contains("Checkpoint selection") && md.contains("![top-down map"));
    assert!(
        md.contains("### The explorer beside the paper's humans"),
        "{md}"
    );
    let maps: Vec<_> = std::fs::read_dir(&rep)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("topdown_"))
        .collect();
    assert_eq!(maps.len(), 2);
    let (ok, _, err) = homeseek(&[
        "report",
        dir.join("nowhere").to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("nowhere"), "{err}");
    // A metrics.json whose key was renamed, or that a newer homeseek wrote,
    // is an error naming the file, never a report of NaNs.
    let metrics_file = run.join("metrics.json");
    let text = std::fs::read_to_string(&metrics_file).unwrap();
    for (bad, says) in [
        (
            text.replacen("\"table\"", "\"tabel\"", 1),
            "missing field `table`",
        ),
        (
            text.replacen("\"homeseek_schema\": 1", "\"homeseek_schema\": 99", 1),
            "newer homeseek",
        ),
    ] {
        std::fs::write(&metrics_file, bad).unwrap();
        let (ok, _, err) = homeseek(&[
            "report",
            run.to_str().unwrap(),
            "--out",
            rep.to_str().unwrap(),
        ]);
        assert!(
            !ok && err.contains("metrics.json") && err.contains(says),
            "{err}"
        );
    }
    std::fs::write(&metrics_file, text).unwrap();

    // Bad input: a missing config, a malformed one.
    let (ok, _, err) = homeseek(&["run", "--config", dir.join("nope.toml").to_str().unwrap()]);
    assert!(!ok && err.contains("nope.toml"), "{err}");
    std::fs::write(&cfg, "name = 3").unwrap();
    let (ok, _, err) = homeseek(&["run", "--config", cfg.to_str().unwrap()]);
    assert!(!ok && err.contains("tiny.toml"), "{err}");
    // A sweep fraction outside (0, 1).
    std::fs::write(&cfg, TINY.replace("sweep = [0.5]", "sweep = [1.5]")).unwrap();
    let (ok, _, err) = homeseek(&["run", "--config", cfg.to_str().unwrap()]);
    assert!(
        !ok && err.contains("tiny.toml") && err.contains("sweep"),
        "{err}"
    );

    // Two training seeds: the second seed's checkpoints have their own
    // folder, and the report pairs the seeds' imitators.
    std::fs::write(
        &cfg,
        TINY.replace("sweep = [0.5]", "seeds = [0, 1]")
            .replace("name = \"tiny\"", "name = \"seeds\""),
    )
    .unwrap();
    let (ok, _, err) = homeseek(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let run = runs.join("seeds");
    for f in [
        "checkpoints/explorer",
        "checkpoints/seed_1/explorer",
        "checkpoints/seed_1/shortest_path",
    ] {
        assert!(run.join(f).join("policy.safetensors").exists(), "{f}");
    }
    let report = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(
        report.contains("averaged over 2 training seeds"),
        "{report}"
    );
}

#[test]
fn train_then_eval_from_the_command_line() {
    let dir = temp_dir("train");
    let s = dir.join("scenes");
    let ds = dir.join("ds");
    let demos = dir.join("demos");
    let p = |x: &std::path::Path| x.to_str().unwrap().to_string();
    assert!(
        homeseek(&[
            "scene",
            "gen",
            "--seed",
            "8",
            "--count",
            "2",
            "--out",
            &p(&s)
        ])
        .0
    );
    assert!(
        homeseek(&[
            "episodes",
            "gen",
            "--scenes",
            &p(&s),
            "--split",
            "train",
            "--count",
            "3",
            "--out",
            &p(&ds)
        ])
        .0
    );
    assert!(
        homeseek(&[
            "demos",
            "gen",
            "--demonstrator",
            "explorer",
            "--episodes",
            &p(&ds),
            "--split",
            "train",
            "--scenes",
            &p(&s),
            "--out",
            &p(&demos)
        ])
        .0
    );
    let config = tiny_train_config(&demos, &s, &dir.join("job"), 2);
    let cfg = dir.join("train.toml");
    std::fs::write(&cfg, &config).unwrap();
    let summary = train_json(&cfg);
    assert_eq!(summary["trajectories"], 6);
    assert_eq!(summary["epochs"].as_array().unwrap().len(), 2);
    let ckpt = dir.join("job/checkpoints/policy");
    let evald = dir.join("eval.json");
    let agg = eval_json(&dir, &ds, &s, &[]);
    assert_eq!(agg["episodes"], 6);
    // The policy's trajectories are a dataset whose replays reproduce them
    // (what `homeseek view --episodes` plays back beside the map).
    let replay_json = |root: &std::path::Path| -> serde_json::Value {
        let (ok, out, err) = homeseek(&[
            "replay",
            "--episodes",
            &p(root),
            "--split",
            "train",
            "--scenes",
            &p(&s),
            "--json",
        ]);
        assert!(ok, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let r = replay_json(&dir.join("trajectories"));
    assert_eq!(r["episodes"], 6);
    assert_eq!(r["diverged"], 0);
    assert!((0.0..=1.0).contains(&agg["success"].as_f64().unwrap()));
    let full: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&evald).unwrap()).unwrap();
    assert_eq!(full["episodes"].as_array().unwrap().len(), 6);
    let steps: Vec<u64> = full["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["steps"].as_u64().unwrap())
        .collect();
    let replayed: Vec<u64> = r["replays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["steps"].as_u64().unwrap())
        .collect();
    assert_eq!(replayed, steps, "each trajectory has the rollout's steps");
    // The demonstrations replay exactly through the Env.
    let r = replay_json(&demos);
    assert_eq!(r["episodes"], 6);
    assert_eq!(r["diverged"], 0);
    // A checkpoint whose config does not match its weights: an error naming
    // the checkpoint and the tensor.
    let bad = dir.join("mismatched");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(
        ckpt.join("policy.safetensors"),
        bad.join("policy.safetensors"),
    )
    .unwrap();
    let meta = std::fs::read_to_string(ckpt.join("checkpoint.json")).unwrap();
    assert!(meta.contains("\"hidden\": 32"));
    std::fs::write(
        bad.join("checkpoint.json"),
        meta.replace("\"hidden\": 32", "\"hidden\": 48"),
    )
    .unwrap();
    let (ok, _, err) = homeseek(&[
        "eval",
        "--checkpoint",
        &p(&bad),
        "--episodes",
        &p(&ds),
        "--split",
        "train",
        "--scenes",
        &p(&s),
    ]);
    assert!(
        !ok && err.contains("mismatched") && err.contains("expects"),
        "{err}"
    );
    // Training on episodes without demonstrations, or a missing checkpoint: errors naming the path.
    std::fs::write(&cfg, config.replace(&p(&demos), &p(&ds))).unwrap();
    let (ok, _, err) = homeseek(&["train", "--config", &p(&cfg)]);
    assert!(!ok && err.contains("reference_replay"), "{err}");
    let (ok, _, err) = homeseek(&[
        "eval",
        "--checkpoint",
        &p(&dir.join("none")),
        "--episodes",
        &p(&ds),
    ]);
    assert!(!ok && err.contains("none"), "{err}");
}

/// `homeseek train --config cfg --json`, which must succeed: its summary.
fn train_json(cfg: &std::path::Path) -> serde_json::Value {
    let (ok, out, err) = homeseek(&["train", "--config", cfg.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    serde_json::from_str(&out).unwrap()
}

/// `homeseek eval` of `dir/job/checkpoints/policy` on the train split of
/// `episodes` in `scenes` (with `extra` flags), writing `dir/eval.json` and
/// `dir/trajectories/`; it must succeed: its aggregate.
fn eval_json(
    dir: &std::path::Path,
    episodes: &std::path::Path,
    scenes: &std::path::Path,
    extra: &[&str],
) -> serde_json::Value {
    let p = |x: std::path::PathBuf| x.to_str().unwrap().to_string();
    let (ckpt, out, trajectories) = (
        p(dir.join("job/checkpoints/policy")),
        p(dir.join("eval.json")),
        p(dir.join("trajectories")),
    );
    let mut args = vec![
        "eval",
        "--checkpoint",
        &ckpt,
        "--episodes",
        episodes.to_str().unwrap(),
        "--split",
        "train",
        "--scenes",
        scenes.to_str().unwrap(),
        "--out",
        &out,
        "--trajectories",
        &trajectories,
        "--json",
    ];
    args.extend_from_slice(extra);
    let (ok, out, err) = homeseek(&args);
    assert!(ok, "{err}");
    serde_json::from_str(&out).unwrap()
}

/// Pick-and-Place through `train` and `eval`: shortest-path demonstrations
/// trained on, the checkpoint evaluated with its phases, and its
/// trajectories a dataset that replays with physics to the same steps.
#[test]
fn pickplace_train_then_eval_from_the_command_line() {
    let dir = temp_dir("pickplace-train");
    let s = dir.join("scenes");
    let ds = dir.join("ds");
    let demos = dir.join("demos");
    let p = |x: &std::path::Path| x.to_str().unwrap().to_string();
    let (ok, _, err) = homeseek(&["scene", "gen", "--seed", "3", "--out", &p(&s)]);
    assert!(ok, "{err}");
    let (ok, _, err) = homeseek(&[
        "episodes",
        "gen",
        "--task",
        "pickplace",
        "--scenes",
        &p(&s),
        "--split",
        "train",
        "--count",
        "3",
        "--out",
        &p(&ds),
    ]);
    assert!(ok, "{err}");
    let (ok, out, err) = homeseek(&[
        "demos",
        "gen",
        "--task",
        "pickplace",
        "--episodes",
        &p(&ds),
        "--split",
        "train",
        "--scenes",
        &p(&s),
        "--out",
        &p(&demos),
        "--json",
    ]);
    assert!(ok, "{err}");
    let made: serde_json::Value = serde_json::from_str(&out).unwrap();
    let written = made["episodes"].as_u64().unwrap()
        - made["failed"].as_array().map_or(0, |f| f.len() as u64);
    assert!(written >= 2, "{made}");
    let preset = homeseek_experiment::Preset::Tiny
        .text_for(homeseek_experiment::Task::PickPlace)
        .unwrap();
    let policy = preset.split("[policy]").nth(1).unwrap();
    let config = format!(
        "task = \"pickplace\"\ndemos = {:?}\nsplit = \"train\"\nscenes = {:?}\nout = {:?}\nepochs = 2\n\n[policy]{policy}",
        p(&demos),
        p(&s),
        p(&dir.join("job"))
    );
    let cfg = dir.join("train.toml");
    std::fs::write(&cfg, &config).unwrap();
    let summary = train_json(&cfg);
    assert_eq!(summary["trajectories"].as_u64(), Some(written));
    assert_eq!(summary["epochs"].as_array().unwrap().len(), 2);
    let evald = dir.join("eval.json");
    let trajectories = dir.join("trajectories");
    let agg = eval_json(&dir, &ds, &s, &["--sample"]);
    assert_eq!(agg["episodes"], 3);
    for phase in ["success", "found", "picked", "reached_receptacle", "placed"] {
        assert!((0.0..=1.0).contains(&agg[phase].as_f64().unwrap()), "{agg}");
    }
    let full = homeseek_experiment::PickPlaceEvalMetrics::from_json(
        &std::fs::read_to_string(&evald).unwrap(),
        "eval.json",
    )
    .unwrap();
    assert_eq!(full.task, "pickplace");
    assert_eq!(full.episodes.len(), 3);
    for e in &full.episodes {
        assert_eq!(e.actions.iter().sum::<u64>(), u64::from(e.steps), "{e:?}");
    }
    // The trajectories replay through the Env, physics and all, to the
    // rollouts' steps.
    let (ok, out, err) = homeseek(&[
        "replay",
        "--pickplace",
        "--episodes",
        &p(&trajectories),
        "--split",
        "train",
        "--scenes",
        &p(&s),
        "--json",
    ]);
    assert!(ok, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (r["episodes"].as_u64(), r["diverged"].as_u64()),
        (Some(3), Some(0)),
        "{r}"
    );
    let replayed: Vec<u64> = r["replays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["steps"].as_u64().unwrap())
        .collect();
    let steps: Vec<u64> = full.episodes.iter().map(|e| u64::from(e.steps)).collect();
    assert_eq!(replayed, steps, "each trajectory has the rollout's steps");
    // An ObjectNav policy on Pick-and-Place demonstrations: an error naming
    // the config and both tasks' action counts.
    std::fs::write(&cfg, config.replace("actions = 9", "actions = 6")).unwrap();
    let (ok, _, err) = homeseek(&["train", "--config", &p(&cfg)]);
    assert!(
        !ok && err.contains("train.toml") && err.contains("Pick-and-Place"),
        "{err}"
    );
    // A vocabulary of the wrong size: refused, naming the right one.
    std::fs::write(
        &cfg,
        config.replace("instruction_vocab = 0", "instruction_vocab = 7"),
    )
    .unwrap();
    let (ok, _, err) = homeseek(&["train", "--config", &p(&cfg)]);
    assert!(!ok && err.contains("instruction_vocab is 7"), "{err}");
}

#[test]
fn the_shipped_configs_parse() {
    for f in [
        "tiny.toml",
        "quick.toml",
        "furnished.toml",
        "medium.toml",
        "full.toml",
        "pilot.toml",
    ] {
        let text = std::fs::read_to_string(
            concat!(env!("CARGO_MANIFEST_DIR"), "/experiment/presets/").to_string() + f,
        )
        .unwrap();
        let v: toml::Value = toml::from_str(&text).unwrap();
        assert!(
            v.get("policy").is_some() && v.get("trainer").is_some(),
            "{f}"
        );
    }
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/train_objectnav.toml"
    ))
    .unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    assert_eq!(v["split"].as_str(), Some("train"));
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/train_pickplace.toml"
    ))
    .unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    assert_eq!(v["task"].as_str(), Some("pickplace"));
    assert_eq!(v["policy"]["actions"].as_integer(), Some(9));
}

#[test]
fn bench_prints_json_figures() {
    let (ok, out, err) = homeseek(&["bench", "--seconds", "0.2"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "procgen_homes_per_s",
        "objectnav_env_steps_per_s_rgbd_128",
        "pickplace_env_steps_per_s_rgbd_128",
        "bc_train_timesteps_per_s_objectnav_policy_64",
    ] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key}");
    }
    assert!(v["render_fps"]["640x480"].as_f64().unwrap() > 0.0);
    assert!(v["physics_ticks_per_s"]["objects"].as_u64().unwrap() > 10);
}

/// `homeseek run --task pickplace --preset tiny`, then `homeseek report` on
/// its folder: every artefact of the Pick-and-Place run exists and parses.
#[test]
fn a_tiny_pickplace_run_writes_its_folder_and_reports() {
    let dir = temp_dir("run_pickplace");
    let runs = dir.join("runs");
    let (ok, out, err) = homeseek(&[
        "run",
        "--task",
        "pickplace",
        "--preset",
        "tiny",
        "--runs",
        runs.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let splits: serde_json::Value = serde_json::from_str(&out).unwrap();
    let keys: Vec<&str> = splits
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["split"].as_str().unwrap())
        .collect();
    assert_eq!(keys, ["new_inits", "new_instructions", "new_homes"]);
    let run = runs.join("pickplace_tiny");
    for f in [
        "config.toml",
        "metrics.json",
        "report.md",
        "log.txt",
        "checkpoints/explorer/policy.safetensors",
        "checkpoints/shortest_path/checkpoint.json",
        "datasets/pickplace/train/train.json.gz",
        "datasets/pickplace/new_homes/content/home_100000.json.gz",
        "scenes/val/home_100000.glb",
        "figures/topdown_home_100000_0.png",
    ] {
        assert!(run.join(f).exists(), "{f}");
    }
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("task = \"pickplace\""), "{config}");
    // The training demonstrations replay through the Env as they were recorded.
    let (ok, out, err) = homeseek(&[
        "replay",
        "--episodes",
        run.join("datasets/pickplace").to_str().unwrap(),
        "--pickplace",
        "--split",
        "train",
        "--scenes",
        run.join("scenes/train").to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}\n{out}");
    // `homeseek report` reads a Pick-and-Place folder.
    let out_dir = dir.join("report");
    let (ok, _, err) = homeseek(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(
        md.contains("new instructions") && md.contains("paper (test)"),
        "{md}"
    );
    assert!(
        out_dir
            .join("0_pickplace_tiny_new_homes_success_spl.png")
            .exists()
    );
    // Pick-and-Place has no medium preset: a clear error.
    let (ok, _, err) = homeseek(&[
        "run",
        "--task",
        "pickplace",
        "--preset",
        "medium",
        "--runs",
        runs.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("no medium"), "{err}");
}

/// `homeseek run` unchanged on homes furnished with real models: the tiny
/// experiment with `furniture = "sweethome3d"` (CI installs the catalogues;
/// elsewhere this skips loudly).
#[test]
fn a_tiny_run_on_furnished_homes() {
    if !sweethome3d_installed("a_tiny_run_on_furnished_homes") {
        return;
    }
    let dir = temp_dir("furnished-run");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny_furnished.toml");
    let text = TINY.replace(
        "name = \"tiny\"",
        "name = \"tiny_furnished\"\nfurniture = \"sweethome3d\"",
    );
    std::fs::write(&cfg, text).unwrap();
    let runs = dir.join("runs");
    let (ok, out, err) = homeseek(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let table: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(table["shortest_path_demonstrator"]["success"], 1.0);
    let run = runs.join("tiny_furnished");
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("furniture = \"sweethome3d\""), "{config}");
    for f in ["metrics.json", "report.md"] {
        assert!(run.join(f).exists(), "{f}");
    }
}
