//! The Pick-and-Place run as Markdown: the three-split table beside the
//! paper's, the imitators paired per split with their intervals, the phases, and
//! the demonstrators beside the paper's people.

use crate::artefacts::PerSource;
use crate::config::ExperimentConfig;
use crate::method::Method;
use crate::pickplace::episodes::PickPlaceSplit;
use crate::pickplace::metrics::{PickPlaceAggregate, PickPlaceComparison, PickPlaceRunMetrics};
use crate::statistics::{MIN_HOMES, Verdict};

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

/// The head of the paired comparisons' table.
const PAIRED_HEAD: &str = "| split | measure | IL on explorer demonstrations | IL on shortest paths | difference (points) | 95% interval | homes | McNemar's p per seed | verdict |\n|---|---|---|---|---|---|---|---|---|\n";

/// The paired comparisons of one split as table rows: success first,
/// then the object found and picked up, with the paper's success figures
/// in the verdict's cell.
fn paired_rows(split: PickPlaceSplit, cmp: Option<&PickPlaceComparison>) -> String {
    let Some(c) = cmp else {
        return format!("| {} | no episodes | | | | | | | |\n", split.label());
    };
    let paper = split.paper();
    let mut s = String::new();
    for (measure, x) in [
        ("success", &c.success),
        ("object found", &c.found),
        ("picked up", &c.picked),
    ] {
        let n = x.episodes * x.seeds.len();
        let share = |k: usize| format!("{:.1}%", 100.0 * k as f64 / n.max(1) as f64);
        let ex: usize = x.seeds.iter().map(|t| t.explorer_successes).sum();
        let sp: usize = x.seeds.iter().map(|t| t.shortest_path_successes).sum();
        let verdict = match (x.verdict, measure) {
            (Verdict::CannotTell, _) if x.homes < MIN_HOMES => {
                "cannot tell: under 10 homes".to_string()
            }
            (Verdict::CannotTell, _) => "cannot tell".to_string(),
            (Verdict::Holds, "success") => format!(
                "the paper's finding holds (paper {:.1}% vs {:.1}%)",
                paper[1].0, paper[0].0
            ),
            (Verdict::Contradicted, "success") => format!(
                "the paper's finding fails (paper {:.1}% vs {:.1}%)",
                paper[1].0, paper[0].0
            ),
            (Verdict::Holds, _) => "IL on explorer demonstrations more often".to_string(),
            (Verdict::Contradicted, _) => "IL on shortest paths more often".to_string(),
        };
        let p: Vec<String> = x
            .seeds
            .iter()
            .map(|t| format!("{}: {:.3}", t.seed, t.p_value))
            .collect();
        s.push_str(&format!(
            "| {} | {measure} | {} | {} | {:+.1} | {:+.1} to {:+.1} | {} | {} | {verdict} |\n",
            split.label(),
            share(ex),
            share(sp),
            100.0 * x.difference,
            100.0 * x.interval[0],
            100.0 * x.interval[1],
            x.homes,
            p.join(", "),
        ));
    }
    s
}

/// One row per split and imitator: success, SPL, steps and the two early
/// phases.
fn imitator_rows(rows: &[(PickPlaceSplit, String, &PerSource<PickPlaceAggregate>)]) -> String {
    let mut s = String::from(
        "| split | | method | episodes | success | SPL | steps | object found | picked up |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (split, tag, a) in rows {
        for (label, x) in [
            ("IL on shortest paths", &a.shortest_path),
            ("IL on explorer demonstrations", &a.explorer),
        ] {
            s.push_str(&format!(
                "| {} | {tag} | {label} | {} | {:.1}% | {:.3} | {:.0} | {:.2} | {:.2} |\n",
                split.label(),
                x.episodes,
                100.0 * x.success,
                x.spl,
                x.steps,
                x.found,
                x.picked
            ));
        }
    }
    s
}

/// The run folder's `report.md`.
pub fn pickplace_report(c: &ExperimentConfig, m: &PickPlaceRunMetrics) -> String {
    let mut out = format!(
        "# homeseek run: {} (Pick-and-Place)\n\nTraining homes: {} (seeds from {}), new homes: {} (seeds from {}), {} rooms. \
         Objects start at random free spots on receptacles; instructions in {} phrasings; {} of them and a quarter of the \
         object-receptacle pairs are held out for the new-instructions split. Policy input {}×{} RGB-D, GPS+compass, the \
         instruction (embedding + LSTM), previous action; {} epochs; {} training seed{}; actions {}.\n\n",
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
        c.training_seeds().len(),
        if c.training_seeds().len() == 1 {
            ""
        } else {
            "s"
        },
        if c.sample_actions {
            "sampled"
        } else {
            "greedy (argmax)"
        },
    );
    out.push_str("## The three splits, beside the paper's Table \"Pick-and-place results\"\n\n");
    out.push_str(&pickplace_table_text(m));
    out.push_str(
        "\nEach split pairs the two imitators on the same episodes: the difference with a 95% bootstrap interval over homes \
         and McNemar's exact test per training seed, for success and for the two stages an imitator reaches long before it \
         succeeds. Too few homes (under 10) decide nothing, whatever the interval.\n\n",
    );
    out.push_str(PAIRED_HEAD);
    for r in &m.splits {
        out.push_str(&paired_rows(r.split, r.comparison.as_ref()));
    }
    if m.splits.iter().any(|r| r.seeds.len() > 1) {
        out.push_str("\n## Each training seed\n\n");
        let rows: Vec<_> = m
            .splits
            .iter()
            .flat_map(|r| {
                r.seeds
                    .iter()
                    .map(move |s| (r.split, format!("seed {}", s.seed), &s.aggregate))
            })
            .collect();
        out.push_str(&imitator_rows(&rows));
    }
    if let Some(sampled) = m
        .splits
        .iter()
        .find_map(|r| r.secondary.as_ref().map(|x| x.sampled))
    {
        out.push_str(&format!(
            "\n## The imitators acting {} (secondary)\n\nEvery seed's imitators again on the same episodes, {} instead.\n\n",
            if sampled { "by sampling" } else { "greedily" },
            if sampled {
                "sampling their actions from the policy"
            } else {
                "taking the likeliest action (argmax)"
            }
        ));
        let rows: Vec<_> = m
            .splits
            .iter()
            .filter_map(|r| {
                r.secondary
                    .as_ref()
                    .map(|x| (r.split, "all seeds".to_string(), &x.aggregate))
            })
            .collect();
        out.push_str(&imitator_rows(&rows));
        out.push('\n');
        out.push_str(PAIRED_HEAD);
        for r in &m.splits {
            if let Some(x) = &r.secondary {
                out.push_str(&paired_rows(r.split, x.comparison.as_ref()));
            }
        }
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
        "\n## Training demonstrations beside the paper's dataset table\n\n\
         OC and SC as Habitat-Web counts them (the paper's columns): the trail's and the fog of war's pixels of Habitat's 256-pixel map of the start's storey, \
         no goals drawn; beside them the 2.5 m voxels visited and the exact share of the floor seen.\n\n\
         | source | kept / attempted | steps | mean length | success | SPL | OC | SC | voxels | SC, exact | uses MOVE_BACKWARD | NO_OP share |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let counted = |x: f64| {
        if x > 0.0 {
            format!("{:.1}%", 100.0 * x)
        } else {
            "-".to_string()
        }
    };
    for (label, s) in [
        ("shortest paths", &d.shortest_path),
        ("explorer", &d.explorer),
    ] {
        let a = &s.aggregate;
        out.push_str(&format!(
            "| {label} | {} / {} | {} | {:.0} | {:.1}% | {:.3} | {} | {} | {:.2} | {:.3} | {:.2} | {:.3} |\n",
            s.episodes,
            s.attempted,
            s.steps,
            a.steps,
            100.0 * a.success,
            a.spl,
            counted(a.habitat_occupancy_coverage),
            counted(a.habitat_sight_coverage),
            a.occupancy_coverage,
            a.sight_coverage,
            a.backward,
            a.no_op_share,
        ));
    }
    out.push_str(
        "| paper: shortest paths | 25,747 | 8.8M | 342 | 100.0% | 0.909 | 9.2% | 42.5% | - | - | never | none |\n\
         | paper: humans | 11,955 | 11.5M | 932 | 86.3% | 0.212 | 26.5% | 70.3% | - | - | often | some |\n\n",
    );
    let (ex, sp) = (&d.explorer.aggregate, &d.shortest_path.aggregate);
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    // Habitat-Web's counts where the run made them, else the voxels and the
    // exact share.
    let (how, [oc, sc], units, note) =
        if sp.habitat_sight_coverage > 0.0 && sp.habitat_occupancy_coverage > 0.0 {
            (
                ", as Habitat-Web counts them",
                [
                    ratio(ex.habitat_occupancy_coverage, sp.habitat_occupancy_coverage),
                    ratio(ex.habitat_sight_coverage, sp.habitat_sight_coverage),
                ],
                ["occupancy coverage", "sight coverage"],
                "",
            )
        } else {
            (
                "",
                [
                    ratio(ex.occupancy_coverage, sp.occupancy_coverage),
                    ratio(ex.sight_coverage, sp.sight_coverage),
                ],
                ["2.5 m voxels visited", "exact sight coverage"],
                ", as Habitat-Web counts coverage; this run did not count it so",
            )
        };
    out.push_str(&format!(
        "Explorer against shortest paths{how}: {oc:.2}x the {}, {sc:.2}x the {}, {:.2}x the episode length \
         (the paper's humans: 2.9x, 1.65x, 2.7x{note}).\n",
        units[0],
        units[1],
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
