//! The Pick-and-Place run as Markdown: the three-split table beside the
//! paper's, the finding per split with its significance, the phases, and
//! the demonstrators beside the paper's people.

use crate::config::ExperimentConfig;
use crate::method::Method;
use crate::pickplace::episodes::PickPlaceSplit;
use crate::pickplace::metrics::{PickPlaceAggregate, PickPlaceRunMetrics};

/// The comparison table: a row per split and method, with the paper's
/// test-split figures beside the imitators' and the demonstrators'.
///
/// ```
/// use homeseek_experiment::{PickPlaceRunMetrics, pickplace_table_text};
/// let m: PickPlaceRunMetrics = serde_json::from_str(r#"{"homeseek_schema": 1, "task": "pickplace", "splits": [],
///   "demonstrations": {"shortest_path": {"episodes": 0, "steps": 0, "attempted": 0, "aggregate": {"episodes": 0, "success": 0.0, "spl": 0.0,
///   "steps": 0.0, "found": 0.0, "picked": 0.0, "reached_receptacle": 0.0, "placed": 0.0, "occupancy_coverage": 0.0, "sight_coverage": 0.0,
///   "backward": 0.0, "backward_share": 0.0, "no_op_share": 0.0}},
///   "explorer": {"episodes": 0, "steps": 0, "attempted": 0, "aggregate": {"episodes": 0, "success": 0.0, "spl": 0.0,
///   "steps": 0.0, "found": 0.0, "picked": 0.0, "reached_receptacle": 0.0, "placed": 0.0, "occupancy_coverage": 0.0, "sight_coverage": 0.0,
///   "backward": 0.0, "backward_share": 0.0, "no_op_share": 0.0}}},
///   "selection": {"shortest_path": {"curve": [], "chosen_epoch": 1}, "explorer": {"curve": [], "chosen_epoch": 1}},
///   "trajectories": [], "episodes": []}"#).unwrap();
/// assert!(pickplace_table_text(&m).starts_with("| split | method |"));
/// ```
pub fn pickplace_table_text(m: &PickPlaceRunMetrics) -> String {
    let mut s = String::from(
        "| split | method | episodes | success | SPL | steps | paper (test): success | SPL |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in &m.splits {
        let paper = r.split.paper();
        for (method, a) in r.table.iter() {
            let p = match method {
                Method::IlShortestPath => Some(paper[0]),
                Method::IlExplorer => Some(paper[1]),
                Method::ExplorerDemonstrator => Some(paper[2]),
                Method::ShortestPathDemonstrator => None,
            };
            let (ps, pl) = p.map_or(("-".to_string(), "-".to_string()), |(a, b)| {
                (format!("{a:.1}%"), format!("{:.3}", b / 100.0))
            });
            s.push_str(&format!(
                "| {} | {} | {} | {:.1}% | {:.3} | {:.0} | {ps} | {pl} |\n",
                r.split.label(),
                pp_label(method),
                a.episodes,
                100.0 * a.success,
                a.spl,
                a.steps,
            ));
        }
    }
    s
}

/// The methods' names in Pick-and-Place reports (the paper's rows: the
/// explorer stands where its humans do).
fn pp_label(m: Method) -> &'static str {
    match m {
        Method::IlShortestPath => "IL on shortest paths",
        Method::IlExplorer => "IL on explorer demonstrations (paper: human demos)",
        Method::ShortestPathDemonstrator => "shortest-path demonstrator",
        Method::ExplorerDemonstrator => "explorer demonstrator (paper: humans)",
    }
}

/// The two-proportion z statistic of `ka` of `na` against `kb` of `nb`.
fn z_of(ka: f64, na: f64, kb: f64, nb: f64) -> f64 {
    let pooled = (ka + kb) / (na + nb).max(1.0);
    let se = (pooled * (1.0 - pooled) * (1.0 / na.max(1.0) + 1.0 / nb.max(1.0))).sqrt();
    if se > 0.0 {
        (ka / na.max(1.0) - kb / nb.max(1.0)) / se
    } else {
        0.0
    }
}

/// Whether the paper's finding holds on one split: IL on the explorer's
/// demonstrations against IL on shortest paths, with the counts and a
/// two-proportion z statistic.
fn finding(split: PickPlaceSplit, ex: &PickPlaceAggregate, sp: &PickPlaceAggregate) -> String {
    let k = |a: &PickPlaceAggregate| (a.success * a.episodes as f64).round();
    let (ka, kb) = (k(ex), k(sp));
    let (na, nb) = (ex.episodes as f64, sp.episodes as f64);
    let z = z_of(ka, na, kb, nb);
    let paper = split.paper();
    let verdict = if ex.success > sp.success {
        format!(
            "IL on explorer demonstrations beats IL on shortest paths, as in the paper ({:.1}% vs {:.1}%)",
            paper[1].0, paper[0].0
        )
    } else if ex.success < sp.success {
        "IL on shortest paths beats IL on explorer demonstrations: the paper's finding is NOT reproduced".into()
    } else {
        "both imitators score the same: the paper's finding is neither reproduced nor contradicted"
            .into()
    };
    let strength = if z.abs() >= 1.96 {
        "significant at the 5% level"
    } else {
        "NOT significant at the 5% level, |z| < 1.96: too few episodes to call it"
    };
    format!(
        "- **{}**: {verdict}: {ka} of {na} vs {kb} of {nb} episodes succeed (two-proportion z = {z:.2}; {strength}).\n",
        split.label()
    )
}

/// The run folder's `report.md`.
pub fn pickplace_report(c: &ExperimentConfig, m: &PickPlaceRunMetrics) -> String {
    let mut out = format!(
        "# homeseek run: {} (Pick-and-Place)\n\nTraining homes: {} (seeds from {}), new homes: {} (seeds from {}), {} rooms. \
         Objects start at random free spots on receptacles; instructions in {} phrasings, {} and a quarter of the \
         object-receptacle pairs held out for the new-instructions split. Policy input {}×{} RGB-D, GPS+compass, the \
         instruction (embedding + LSTM), previous action; {} epochs; actions {}.\n\n",
        c.name,
        c.train_homes,
        c.train_seed,
        c.val_homes,
        c.val_seed,
        c.rooms,
        homeseek_tasks::PHRASINGS.len(),
        homeseek_tasks::HELD_OUT_PHRASINGS,
        c.image_size,
        c.image_size,
        c.epochs,
        if c.sample_actions {
            "sampled"
        } else {
            "greedy (argmax)"
        },
    );
    out.push_str("## The three splits, beside the paper's Table \"Pick-and-place results\"\n\n");
    out.push_str(&pickplace_table_text(m));
    out.push('\n');
    for r in &m.splits {
        out.push_str(&finding(
            r.split,
            &r.table.il_explorer,
            &r.table.il_shortest_path,
        ));
    }
    out.push_str(
        "\n## Phases (share of episodes)\n\n| split | method | object found | picked up | receptacle reached | placed | success |\n|---|---|---|---|---|---|---|\n",
    );
    for r in &m.splits {
        for (method, a) in r.table.iter() {
            out.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |\n",
                r.split.label(),
                pp_label(method),
                a.found,
                a.picked,
                a.reached_receptacle,
                a.placed,
                a.success
            ));
        }
    }
    let d = &m.demonstrations;
    out.push_str(
        "\n## Training demonstrations beside the paper's dataset table\n\n| source | kept / attempted | steps | mean length | success | SPL | OC | SC | uses MOVE_BACKWARD | NO_OP share |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (label, s) in [
        ("shortest paths", &d.shortest_path),
        ("explorer", &d.explorer),
    ] {
        let a = &s.aggregate;
        out.push_str(&format!(
            "| {label} | {} / {} | {} | {:.0} | {:.1}% | {:.3} | {:.2} | {:.3} | {:.2} | {:.3} |\n",
            s.episodes,
            s.attempted,
            s.steps,
            a.steps,
            100.0 * a.success,
            a.spl,
            a.occupancy_coverage,
            a.sight_coverage,
            a.backward,
            a.no_op_share,
        ));
    }
    out.push_str(
        "| paper: shortest paths | 25,747 | 8.8M | 342 | 100.0% | 0.909 | 9.2% | 0.425 | never | none |\n\
         | paper: humans | 11,955 | 11.5M | 932 | 86.3% | 0.212 | 26.5% | 0.703 | often | some |\n\n",
    );
    let (ex, sp) = (&d.explorer.aggregate, &d.shortest_path.aggregate);
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    out.push_str(&format!(
        "Explorer against shortest paths: {:.2}x the occupancy coverage, {:.2}x the sight coverage, {:.2}x the episode length \
         (the paper's humans: 2.9x, 1.65x, 2.7x). Occupancy coverage here counts 2.5 m voxels visited; the paper's is a percentage of the house.\n",
        ratio(ex.occupancy_coverage, sp.occupancy_coverage),
        ratio(ex.sight_coverage, sp.sight_coverage),
        ratio(ex.steps, sp.steps),
    ));
    let sel = crate::report::selection_rows(&m.selection);
    if !sel.is_empty() {
        out.push_str("\n## Checkpoint selection (held-out episodes of the training homes)\n\nThe best success, then SPL, then the share of episodes where the object was picked up (the tie-break while nothing succeeds yet); ties go to the later epoch.\n\n| policy | epoch | success | SPL | chosen |\n|---|---|---|---|---|\n");
        out.push_str(&sel);
    }
    out.push_str(&crate::report::trajectories_section(
        "one new-homes episode per home",
        "where the object starts and the receptacle",
        &m.trajectories,
    ));
    out
}
