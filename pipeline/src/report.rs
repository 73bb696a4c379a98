//! `homeseek report RUN...`: a Markdown summary of one or more run folders
//! (the comparison table, behaviour metrics, success against demonstration
//! count, the training demonstrations, actions, checkpoint selection) and
//! PNG figures (episode-length and action histograms, success and SPL bars,
//! top-down maps with trajectories).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::experiment::{ACTION_NAMES, demonstrations_table, finding_text, selection_rows};
use crate::figures::{Canvas, METHODS};

#[derive(Args)]
pub struct ReportArgs {
    /// Run folders (each with `metrics.json`).
    #[arg(required = true)]
    runs: Vec<PathBuf>,
    /// Output folder for `report.md` and the figures.
    #[arg(long, default_value = "runs/report")]
    out: PathBuf,
}

pub fn report(a: ReportArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut md = String::from("# homeseek report\n\n");
    md.push_str("Colours in the figures: red IL on shortest paths, blue IL on explorer demonstrations, orange the shortest-path demonstrator, green the explorer. On top-down maps: black the start, gold the goal objects, grey the navigable floor.\n\n");
    let mut sweep = Vec::new();
    for (r, run) in a.runs.iter().enumerate() {
        let path = run.join("metrics.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let m: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
        let table = m
            .get("table")
            .with_context(|| format!("{}: no \"table\"", path.display()))?;
        let episodes = m["episodes"]
            .as_array()
            .with_context(|| format!("{}: no \"episodes\"", path.display()))?;
        let name = run
            .file_name()
            .map_or(format!("run{r}"), |n| n.to_string_lossy().to_string());
        md.push_str(&format!("## {name}\n\n"));
        let demos = &m["demonstrations"];
        md.push_str(&format!(
            "Demonstrations: explorer {} episodes / {} steps, shortest path {} episodes / {} steps.\n\n",
            demos["explorer"]["episodes"], demos["explorer"]["steps"], demos["shortest_path"]["episodes"], demos["shortest_path"]["steps"]
        ));
        md.push_str("| method | episodes | success | SPL | SoftSPL | steps | OC | SC | ES | GRTS | peeks | panoramic | beeline |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (key, label, _) in METHODS {
            let t = &table[key];
            let f = |k: &str| t[k].as_f64().unwrap_or(f64::NAN);
            md.push_str(&format!(
                "| {label} | {} | {:.1}% | {:.3} | {:.3} | {:.1} | {:.2} | {:.3} | {:.2} | {:.1} | {:.2} | {:.2} | {:.2} |\n",
                t["episodes"], 100.0 * f("success"), f("spl"), f("soft_spl"), f("steps"), f("occupancy_coverage"),
                f("sight_coverage"), f("exhaustive_search"), f("goal_room_time"), f("peeks"), f("panoramic_turns"), f("beeline")
            ));
        }
        let rate = |k: &str| {
            (
                table[k]["success"].as_f64().unwrap_or(f64::NAN),
                table[k]["episodes"].as_u64().unwrap_or(0) as usize,
            )
        };
        md.push_str(&format!(
            "\n{}\n",
            finding_text(rate("il_explorer"), rate("il_shortest_path"))
        ));
        // Success and SPL bars.
        let mut c = Canvas::new(320, 200);
        let groups = ["success", "spl"]
            .iter()
            .map(|k| {
                METHODS
                    .iter()
                    .map(|(m, _, _)| table[*m][*k].as_f64().unwrap_or(0.0))
                    .collect()
            })
            .collect::<Vec<_>>();
        c.bars(&groups);
        let bars = a.out.join(format!("{r}_{name}_success_spl.png"));
        c.save(&bars)?;
        // Episode-length histogram: 10 bins of 50 steps, fraction of episodes.
        let mut hist = vec![vec![0.0f64; 4]; 10];
        for e in episodes {
            for (k, (key, _, _)) in METHODS.iter().enumerate() {
                let steps = e[key]["steps"].as_f64().unwrap_or(0.0);
                let bin = ((steps / 50.0) as usize).min(9);
                hist[bin][k] += 1.0 / episodes.len().max(1) as f64;
            }
        }
        let mut c = Canvas::new(640, 200);
        c.bars(&hist);
        let lengths = a.out.join(format!("{r}_{name}_episode_lengths.png"));
        c.save(&lengths)?;
        md.push_str(&format!(
            "\n![success and SPL]({}) ![episode lengths, bins of 50 steps]({})\n\n",
            bars.file_name().expect("a file").to_string_lossy(),
            lengths.file_name().expect("a file").to_string_lossy()
        ));
        // The training demonstrations (the paper's dataset table).
        if demos["explorer"].get("aggregate").is_some() {
            md.push_str("Training demonstrations:\n\n");
            md.push_str(&demonstrations_table(demos));
            md.push('\n');
        }
        // Action histograms: a group per action, a bar per method.
        if let Some(actions) = m.get("actions").filter(|v| v.is_object()) {
            let groups: Vec<Vec<f64>> = (0..6)
                .map(|k| {
                    METHODS
                        .iter()
                        .map(|(key, _, _)| actions[*key][k].as_f64().unwrap_or(0.0))
                        .collect()
                })
                .collect();
            let mut c = Canvas::new(480, 200);
            c.bars(&groups);
            let fig = a.out.join(format!("{r}_{name}_actions.png"));
            c.save(&fig)?;
            md.push_str(&format!(
                "Actions (fraction of steps; groups left to right: {}):\n\n![actions]({})\n\n| method | {} |\n|---|---|---|---|---|---|---|\n",
                ACTION_NAMES.join(", "),
                fig.file_name().expect("a file").to_string_lossy(),
                ACTION_NAMES.join(" | ")
            ));
            for (key, label, _) in METHODS {
                let cells: Vec<String> = (0..6)
                    .map(|k| format!("{:.3}", actions[key][k].as_f64().unwrap_or(f64::NAN)))
                    .collect();
                md.push_str(&format!("| {label} | {} |\n", cells.join(" | ")));
            }
            md.push('\n');
        }
        // Checkpoint selection curves.
        {
            let rows = selection_rows(&m["selection"]);
            if !rows.is_empty() {
                md.push_str("Checkpoint selection on further unseen homes:\n\n| policy | epoch | success | SPL | chosen |\n|---|---|---|---|---|\n");
                md.push_str(&rows);
                md.push('\n');
            }
        }
        // The run's own dataset-size sweep.
        if let Some(sw) = m["sweep"].as_array().filter(|v| !v.is_empty()) {
            let groups: Vec<Vec<f64>> = sw
                .iter()
                .map(|p| {
                    ["il_shortest_path", "il_explorer"]
                        .iter()
                        .map(|k| p[*k]["success"].as_f64().unwrap_or(0.0))
                        .collect()
                })
                .collect();
            let mut c = Canvas::new(80 * groups.len() + 40, 200);
            c.bars_with(&groups, &[METHODS[0].2, METHODS[1].2]);
            let fig = a.out.join(format!("{r}_{name}_dataset_size.png"));
            c.save(&fig)?;
            md.push_str(&format!(
                "Success against dataset size (groups: growing fractions of the demonstrations; red IL on shortest paths, blue IL on explorer):\n\n![dataset size]({})\n\n| fraction | explorer demonstrations | IL on explorer | shortest-path demonstrations | IL on shortest paths |\n|---|---|---|---|---|\n",
                fig.file_name().expect("a file").to_string_lossy()
            ));
            for p in sw {
                md.push_str(&format!(
                    "| {} | {} | {:.1}% | {} | {:.1}% |\n",
                    p["fraction"],
                    p["explorer"]["episodes"],
                    100.0 * p["il_explorer"]["success"].as_f64().unwrap_or(f64::NAN),
                    p["shortest_path"]["episodes"],
                    100.0
                        * p["il_shortest_path"]["success"]
                            .as_f64()
                            .unwrap_or(f64::NAN)
                ));
            }
            md.push('\n');
        }
        // Top-down maps with trajectories, copied from the run.
        for t in m["trajectories"].as_array().into_iter().flatten() {
            let Some(fig) = t["figure"].as_str() else {
                continue;
            };
            let from = run.join(fig);
            let to = a.out.join(format!(
                "{r}_{name}_{}",
                from.file_name()
                    .map_or(String::new(), |f| f.to_string_lossy().to_string())
            ));
            std::fs::copy(&from, &to)
                .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
            md.push_str(&format!(
                "![top-down map, {} episode {}]({})\n",
                t["scene"].as_str().unwrap_or(""),
                t["episode"].as_str().unwrap_or(""),
                to.file_name().expect("a file").to_string_lossy()
            ));
        }
        md.push('\n');
        sweep.push((
            name,
            demos["explorer"]["episodes"].as_u64().unwrap_or(0),
            table["il_shortest_path"]["success"]
                .as_f64()
                .unwrap_or(f64::NAN),
            table["il_explorer"]["success"].as_f64().unwrap_or(f64::NAN),
        ));
    }
    if sweep.is_empty() {
        bail!("no runs given");
    }
    if sweep.len() > 1 {
        sweep.sort_by_key(|s| s.1);
        md.push_str("## Success against dataset size\n\n| run | explorer demonstrations | IL on shortest paths | IL on explorer |\n|---|---|---|---|\n");
        for (name, n, a, b) in &sweep {
            md.push_str(&format!(
                "| {name} | {n} | {:.1}% | {:.1}% |\n",
                100.0 * a,
                100.0 * b
            ));
        }
    }
    let out = a.out.join("report.md");
    std::fs::write(&out, md).with_context(|| format!("writing {}", out.display()))?;
    println!("{}", out.display());
    Ok(())
}
