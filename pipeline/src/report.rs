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
    ACTION_NAMES, Method, PickPlaceRunMetrics, RunMetrics, action_row, baselines_text,
    demonstrations_table, difficulty_section, explorer_beside_humans, finding_text,
    pickplace_table_text, selection_rows, statistics_section, wilson_interval,
};

use crate::figures::{BarSeries, Bars, LineSeries, Lines, colour};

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
        if let Some(b) = &m.baselines {
            for (label, t) in [
                ("blind imitator (baseline)", &b.blind_imitator),
                ("random walker (baseline)", &b.random_walker),
            ] {
                md.push_str(&format!(
                    "| {label} | {} | {:.1}% | {:.3} | {:.3} | {:.1} | {:.2} | {:.3} | {:.2} | {:.1} | {:.2} | {:.2} | {:.2} |\n",
                    t.episodes, 100.0 * t.success, t.spl, t.soft_spl, t.steps, t.occupancy_coverage,
                    t.sight_coverage, t.exhaustive_search, t.goal_room_time, t.peeks, t.panoramic_turns, t.beeline
                ));
            }
        }
        md.push_str(&format!(
            "\n{}\n\n{}",
            finding_text(&table.il_explorer, &table.il_shortest_path),
            baselines_text(&m)
        ));
        // The paired statistics and the episodes' difficulty, as the run's
        // own report has them (absent from runs written before them).
        md.push_str(
            &statistics_section(&m)
                .replace("\n## ", "\n### ")
                .replacen("## ", "### ", 1),
        );
        md.push_str(&difficulty_section(&m).replacen("## ", "### ", 1));
        md.push_str(&explorer_beside_humans(&table.explorer_demonstrator));
        // Success and SPL bars, success with its 95% interval.
        let bars = a.out.join(format!("{r}_{name}_success_spl.png"));
        success_spl_bars(
            &format!("{name}: unseen homes"),
            table
                .iter()
                .map(|(k, t)| (k, t.success, t.spl, t.episodes))
                .collect(),
        )
        .save(&bars, (640, 400))?;
        // Episode lengths: 10 bins of 50 steps, the share of episodes.
        let episodes = &m.episodes;
        let lengths = a.out.join(format!("{r}_{name}_episode_lengths.png"));
        Bars {
            title: format!("{name}: episode lengths"),
            groups: (0..10)
                .map(|b| {
                    if b < 9 {
                        format!("{}-{}", 50 * b, 50 * b + 49)
                    } else {
                        "450+".into()
                    }
                })
                .collect(),
            x_label: "steps".into(),
            y_label: "share of episodes".into(),
            y_max: 1.0,
            series: Method::ALL
                .iter()
                .map(|&method| {
                    let mut bins = vec![0.0; 10];
                    for e in episodes {
                        let bin = ((e.methods[method].steps as f64 / 50.0) as usize).min(9);
                        bins[bin] += 1.0 / episodes.len().max(1) as f64;
                    }
                    BarSeries {
                        label: method.label().into(),
                        colour: colour(method),
                        values: bins.into_iter().map(|v| (v, None)).collect(),
                    }
                })
                .collect(),
        }
        .save(&lengths, (900, 400))?;
        md.push_str(&format!(
            "\n![success and SPL]({}) ![episode lengths, bins of 50 steps]({})\n\n",
            file_name(&bars),
            file_name(&lengths)
        ));
        // The training demonstrations (the paper's dataset table).
        md.push_str("Training demonstrations:\n\n");
        md.push_str(&demonstrations_table(demos));
        md.push('\n');
        // Actions: a group per action, a bar per method.
        let fig = a.out.join(format!("{r}_{name}_actions.png"));
        Bars {
            title: format!("{name}: actions on the unseen homes"),
            groups: ACTION_NAMES.iter().map(|s| s.to_string()).collect(),
            x_label: "action".into(),
            y_label: "share of steps".into(),
            y_max: m
                .actions
                .iter()
                .flat_map(|(_, f)| f.iter().copied())
                .fold(0.0, f64::max),
            series: m
                .actions
                .iter()
                .map(|(method, f)| BarSeries {
                    label: method.label().into(),
                    colour: colour(method),
                    values: f.iter().map(|v| (*v, None)).collect(),
                })
                .collect(),
        }
        .save(&fig, (900, 400))?;
        md.push_str(&format!(
            "Actions (fraction of steps):\n\n![actions]({})\n\n| method | {} |\n|---|---|---|---|---|---|---|\n",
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
            let fig = a.out.join(format!("{r}_{name}_dataset_size.png"));
            let line = |method: Method| LineSeries {
                label: method.label().into(),
                colour: colour(method),
                points: m
                    .sweep
                    .iter()
                    .filter_map(|p| {
                        let agg = p.imitator(method)?;
                        let ci = wilson_interval(agg.success, agg.episodes);
                        Some((
                            p.explorer.episodes as f64,
                            100.0 * agg.success,
                            Some([100.0 * ci[0], 100.0 * ci[1]]),
                        ))
                    })
                    .collect(),
            };
            let series = vec![line(Method::IlShortestPath), line(Method::IlExplorer)];
            let top = series
                .iter()
                .flat_map(|s| s.points.iter().filter_map(|p| p.2.map(|c| c[1])))
                .fold(10.0, f64::max);
            Lines {
                title: format!("{name}: success against dataset size (95% Wilson band)"),
                x_label: "explorer demonstrations (shortest paths matched in steps)".into(),
                y_label: "success on unseen homes (%)".into(),
                y_max: top,
                series,
            }
            .save(&fig, (720, 420))?;
            md.push_str(&format!(
                "Success against dataset size:\n\n![dataset size]({})\n\n| fraction | explorer demonstrations | IL on explorer | shortest-path demonstrations | IL on shortest paths |\n|---|---|---|---|---|\n",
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

/// Success and SPL per method, success with its 95% Wilson interval.
/// `rows`: `(method, success, SPL, episodes)`.
fn success_spl_bars(title: &str, rows: Vec<(Method, f64, f64, usize)>) -> Bars {
    Bars {
        title: title.into(),
        groups: vec!["success".into(), "SPL".into()],
        x_label: "measure".into(),
        y_label: "share of episodes / SPL".into(),
        y_max: 1.0,
        series: rows
            .into_iter()
            .map(|(method, success, spl, episodes)| BarSeries {
                label: method.label().into(),
                colour: colour(method),
                values: vec![
                    (success, Some(wilson_interval(success, episodes))),
                    (spl, None),
                ],
            })
            .collect(),
    }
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
        let fig = a
            .out
            .join(format!("{r}_{name}_{}_success_spl.png", s.split.key()));
        success_spl_bars(
            &format!("{name}: {}", s.split.label()),
            s.table
                .iter()
                .map(|(k, t)| (k, t.success, t.spl, t.episodes))
                .collect(),
        )
        .save(&fig, (640, 400))?;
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
