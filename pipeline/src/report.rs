//! `homeseek report RUN...`: a Markdown summary of one or more run folders
//! (the comparison table, behaviour metrics, success against demonstration
//! count, the training demonstrations, actions, checkpoint selection) and
//! PNG figures (episode-length and action histograms, success and SPL bars,
//! top-down maps with trajectories). Each run's `metrics.json` is read as
//! the library's [`RunMetrics`], or [`PickPlaceRunMetrics`] when its
//! `task` is `"pickplace"` (the three-split table, success and SPL bars per
//! split, the maps): a file that is neither is an error.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use homeseek_experiment::{
    ACTION_NAMES, Method, PickPlaceRunMetrics, RunMetrics, action_row, demonstrations_table,
    finding_text, pickplace_table_text, selection_rows,
};

use crate::figures::{Canvas, colour};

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
        let name = run
            .file_name()
            .map_or(format!("run{r}"), |n| n.to_string_lossy().to_string());
        if is_pickplace(&text) {
            let m = PickPlaceRunMetrics::from_json(&text, &path.display().to_string())?;
            pickplace_section(&a, r, &name, run, &m, &mut md)?;
            continue;
        }
        let m = RunMetrics::from_json(&text, &path.display().to_string())?;
        let table = &m.table;
        md.push_str(&format!("## {name}\n\n"));
        let demos = &m.demonstrations;
        md.push_str(&format!(
            "Demonstrations: explorer {} episodes / {} steps, shortest path {} episodes / {} steps.\n\n",
            demos.explorer.episodes, demos.explorer.steps, demos.shortest_path.episodes, demos.shortest_path.steps
        ));
        md.push_str("| method | episodes | success | SPL | SoftSPL | steps | OC | SC | ES | GRTS | peeks | panoramic | beeline |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (method, t) in table.iter() {
            md.push_str(&format!(
                "| {} | {} | {:.1}% | {:.3} | {:.3} | {:.1} | {:.2} | {:.3} | {:.2} | {:.1} | {:.2} | {:.2} | {:.2} |\n",
                method.label(), t.episodes, 100.0 * t.success, t.spl, t.soft_spl, t.steps, t.occupancy_coverage,
                t.sight_coverage, t.exhaustive_search, t.goal_room_time, t.peeks, t.panoramic_turns, t.beeline
            ));
        }
        md.push_str(&format!(
            "\n{}\n",
            finding_text(&table.il_explorer, &table.il_shortest_path)
        ));
        // Success and SPL bars.
        let mut c = Canvas::new(320, 200);
        let groups = [
            table.iter().map(|(_, t)| t.success).collect(),
            table.iter().map(|(_, t)| t.spl).collect(),
        ];
        c.bars(&groups);
        let bars = a.out.join(format!("{r}_{name}_success_spl.png"));
        c.save(&bars)?;
        // Episode-length histogram: 10 bins of 50 steps, fraction of episodes.
        let mut hist = vec![vec![0.0f64; 4]; 10];
        let episodes = &m.episodes;
        for e in episodes {
            for (k, (_, rollout)) in e.methods.iter().enumerate() {
                let bin = ((rollout.steps as f64 / 50.0) as usize).min(9);
                hist[bin][k] += 1.0 / episodes.len().max(1) as f64;
            }
        }
        let mut c = Canvas::new(640, 200);
        c.bars(&hist);
        let lengths = a.out.join(format!("{r}_{name}_episode_lengths.png"));
        c.save(&lengths)?;
        md.push_str(&format!(
            "\n![success and SPL]({}) ![episode lengths, bins of 50 steps]({})\n\n",
            file_name(&bars),
            file_name(&lengths)
        ));
        // The training demonstrations (the paper's dataset table).
        md.push_str("Training demonstrations:\n\n");
        md.push_str(&demonstrations_table(demos));
        md.push('\n');
        // Action histograms: a group per action, a bar per method.
        let groups: Vec<Vec<f64>> = (0..6)
            .map(|k| m.actions.iter().map(|(_, f)| f[k]).collect())
            .collect();
        let mut c = Canvas::new(480, 200);
        c.bars(&groups);
        let fig = a.out.join(format!("{r}_{name}_actions.png"));
        c.save(&fig)?;
        md.push_str(&format!(
            "Actions (fraction of steps; groups left to right: {}):\n\n![actions]({})\n\n| method | {} |\n|---|---|---|---|---|---|---|\n",
            ACTION_NAMES.join(", "),
            file_name(&fig),
            ACTION_NAMES.join(" | ")
        ));
        for (method, f) in m.actions.iter() {
            md.push_str(&action_row(method.label(), f));
        }
        md.push('\n');
        // Checkpoint selection curves.
        let rows = selection_rows(&m.selection);
        if !rows.is_empty() {
            md.push_str("Checkpoint selection on further unseen homes:\n\n| policy | epoch | success | SPL | chosen |\n|---|---|---|---|---|\n");
            md.push_str(&rows);
            md.push('\n');
        }
        // The run's own dataset-size sweep.
        if !m.sweep.is_empty() {
            let groups: Vec<Vec<f64>> = m
                .sweep
                .iter()
                .map(|p| vec![p.il_shortest_path.success, p.il_explorer.success])
                .collect();
            let mut c = Canvas::new(80 * groups.len() + 40, 200);
            c.bars_with(
                &groups,
                &[colour(Method::IlShortestPath), colour(Method::IlExplorer)],
            );
            let fig = a.out.join(format!("{r}_{name}_dataset_size.png"));
            c.save(&fig)?;
            md.push_str(&format!(
                "Success against dataset size (groups: growing fractions of the demonstrations; red IL on shortest paths, blue IL on explorer):\n\n![dataset size]({})\n\n| fraction | explorer demonstrations | IL on explorer | shortest-path demonstrations | IL on shortest paths |\n|---|---|---|---|---|\n",
                file_name(&fig)
            ));
            for p in &m.sweep {
                md.push_str(&format!(
                    "| {:?} | {} | {:.1}% | {} | {:.1}% |\n",
                    p.fraction,
                    p.explorer.episodes,
                    100.0 * p.il_explorer.success,
                    p.shortest_path.episodes,
                    100.0 * p.il_shortest_path.success
                ));
            }
            md.push('\n');
        }
        // Top-down maps with trajectories, copied from the run.
        copy_maps(&a, r, &name, run, &m.trajectories, &mut md)?;
        sweep.push((
            name,
            demos.explorer.episodes,
            table.il_shortest_path.success,
            table.il_explorer.success,
        ));
    }
    if a.runs.is_empty() {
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

fn file_name(p: &std::path::Path) -> String {
    p.file_name()
        .map_or(String::new(), |f| f.to_string_lossy().to_string())
}

/// Whether a `metrics.json` is a Pick-and-Place run's (its `task` key).
fn is_pickplace(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text)
        .is_ok_and(|v| v.get("task").and_then(|t| t.as_str()) == Some("pickplace"))
}

/// A Pick-and-Place run's section: the three-split table, success and SPL
/// bars per split, the maps copied from the run.
fn pickplace_section(
    a: &ReportArgs,
    r: usize,
    name: &str,
    run: &std::path::Path,
    m: &PickPlaceRunMetrics,
    md: &mut String,
) -> Result<()> {
    md.push_str(&format!("## {name} (Pick-and-Place)\n\n"));
    let d = &m.demonstrations;
    md.push_str(&format!(
        "Demonstrations: explorer {} of {} kept / {} steps, shortest path {} / {} steps.\n\n",
        d.explorer.episodes,
        d.explorer.attempted,
        d.explorer.steps,
        d.shortest_path.episodes,
        d.shortest_path.steps
    ));
    md.push_str(&pickplace_table_text(m));
    md.push('\n');
    for s in &m.splits {
        let mut c = Canvas::new(320, 200);
        let groups = [
            s.table.iter().map(|(_, t)| t.success).collect(),
            s.table.iter().map(|(_, t)| t.spl).collect(),
        ];
        c.bars(&groups);
        let fig = a
            .out
            .join(format!("{r}_{name}_{}_success_spl.png", s.split.key()));
        c.save(&fig)?;
        md.push_str(&format!(
            "![{}: success and SPL]({})\n",
            s.split.label(),
            file_name(&fig)
        ));
    }
    md.push('\n');
    copy_maps(a, r, name, run, &m.trajectories, md)
}

/// Copies a run's top-down maps into the report and links them.
fn copy_maps(
    a: &ReportArgs,
    r: usize,
    name: &str,
    run: &std::path::Path,
    trajectories: &[homeseek_experiment::TrajectoryRecord],
    md: &mut String,
) -> Result<()> {
    for t in trajectories {
        let from = run.join(&t.figure);
        let to = a.out.join(format!("{r}_{name}_{}", file_name(&from)));
        std::fs::copy(&from, &to)
            .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
        md.push_str(&format!(
            "![top-down map, {} episode {}]({})\n",
            t.scene,
            t.episode,
            file_name(&to)
        ));
    }
    md.push('\n');
    Ok(())
}
