//! A run's results as Markdown: the comparison table, the finding with its
//! significance, behaviour metrics, actions, selection and the sweep.

use crate::aggregate::Aggregate;
use crate::artefacts::{DemoSummary, PerSource, RunMetrics, SelectionCurve};
use crate::config::ExperimentConfig;
use crate::method::{Method, PerMethod};
use crate::rollout::{ACTION_NAMES, RolloutRecord};

/// The comparison table: a row per method.
pub fn table_text(t: &PerMethod<Aggregate>) -> String {
    table_text_for(t, false)
}

/// The comparison table of a run whose explorer source was people's
/// demonstrations when `human` (the imitator's row says so).
pub fn table_text_for(t: &PerMethod<Aggregate>, human: bool) -> String {
    let mut s = String::from(
        "| method | episodes | success | SPL | steps | sight coverage |\n|---|---|---|---|---|---|\n",
    );
    for (m, a) in t.iter() {
        s.push_str(&format!(
            "| {} | {} | {:.1}% | {:.3} | {:.1} | {:.3} |\n",
            m.label_for(human),
            a.episodes,
            100.0 * a.success,
            a.spl,
            a.steps,
            a.sight_coverage
        ));
    }
    s
}

/// Whether the paper's finding holds: IL on explorer demonstrations
/// against IL on shortest paths, with the success counts and a
/// two-proportion z statistic so that small samples read as such.
///
/// ```
/// use homeseek_experiment::{Aggregate, finding_text};
///
/// let a = |success, episodes| Aggregate { success, episodes, ..Aggregate::default() };
/// let s = finding_text(&a(0.5, 100), &a(0.1, 100));
/// assert!(s.contains("as in the paper") && s.contains("significant at the 5% level"));
/// assert!(finding_text(&a(0.5, 4), &a(0.25, 4)).contains("NOT significant"));
/// ```
pub fn finding_text(explorer: &Aggregate, shortest: &Aggregate) -> String {
    let (ka, kb) = (
        (explorer.success * explorer.episodes as f64).round(),
        (shortest.success * shortest.episodes as f64).round(),
    );
    let (na, nb) = (
        explorer.episodes.max(1) as f64,
        shortest.episodes.max(1) as f64,
    );
    let pooled = (ka + kb) / (na + nb);
    let se = (pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb)).sqrt();
    let z = if se > 0.0 {
        (ka / na - kb / nb) / se
    } else {
        0.0
    };
    let verdict = if explorer.success > shortest.success {
        "IL on explorer demonstrations beats IL on shortest paths here, as in the paper (31.6% vs 4.4%)"
    } else if explorer.success < shortest.success {
        "IL on shortest paths beats IL on explorer demonstrations here: the paper's finding is NOT reproduced"
    } else {
        "Both imitation policies score the same here: the paper's finding is neither reproduced nor contradicted"
    };
    let strength = if z.abs() >= 1.96 {
        "the difference is significant at the 5% level"
    } else {
        "the difference is NOT significant at the 5% level, |z| < 1.96: too few episodes to call it"
    };
    format!(
        "{verdict}: {ka} of {na} vs {kb} of {nb} episodes succeed (two-proportion z = {z:.2}; {strength})."
    )
}

/// The paper's dataset table: per source its episodes, steps, success,
/// SPL and coverage.
pub fn demonstrations_table(d: &PerSource<DemoSummary>) -> String {
    let mut out = String::from(
        "| source | episodes | steps | success | SPL | OC | SC |\n|---|---|---|---|---|---|---|\n",
    );
    for (s, label) in [
        (&d.shortest_path, "shortest paths"),
        (&d.explorer, "explorer"),
    ] {
        let a = &s.aggregate;
        out.push_str(&format!(
            "| {label} | {} | {} | {:.1}% | {:.3} | {:.2} | {:.3} |\n",
            s.episodes,
            s.steps,
            100.0 * a.success,
            a.spl,
            a.occupancy_coverage,
            a.sight_coverage
        ));
    }
    out
}

/// The explorer on the unseen homes beside the paper's humans on its
/// training split (success 88.9%, SPL 39.9%; sight coverage, exhaustive
/// search, peeks, panoramic turns and beelines from its behaviour table):
/// how human-like the stand-in for people is.
///
/// ```
/// use homeseek_experiment::{Aggregate, explorer_beside_humans};
/// let s = explorer_beside_humans(&Aggregate { success: 0.9, spl: 0.7, ..Aggregate::default() });
/// assert!(s.contains("| SPL | 0.700 | 0.399 |"), "{s}");
/// // Runs that measured it add sight coverage as Habitat-Web counts it.
/// assert!(!s.contains("as Habitat-Web counts it |"));
/// let a = Aggregate {
///     habitat_sight_coverage: Some(0.6), habitat_exhaustive_search: Some(0.25),
///     habitat_occupancy_coverage: Some(0.1), ..Aggregate::default()
/// };
/// let s = explorer_beside_humans(&a);
/// assert!(s.contains("| exhaustive search, as Habitat-Web counts it | 25.0% | 52.1% |"), "{s}");
/// assert!(s.contains("| occupancy coverage, as Habitat-Web counts it | 10.0% | 17.9% |"), "{s}");
/// ```
pub fn explorer_beside_humans(a: &Aggregate) -> String {
    let pct = |x: f64| format!("{:.1}%", 100.0 * x);
    let mut out = String::from(
        "\n### The explorer beside the paper's humans\n\n| measure | explorer (unseen homes) | humans (paper, training split) |\n|---|---|---|\n",
    );
    let mut rows = vec![
        ("success", pct(a.success), "88.9%"),
        ("SPL", format!("{:.3}", a.spl), "0.399"),
        ("sight coverage", pct(a.sight_coverage), "70.3%"),
        ("exhaustive search", pct(a.exhaustive_search), "52.1%"),
    ];
    if let Some(occupancy) = a.habitat_occupancy_coverage {
        rows.push((
            "occupancy coverage, as Habitat-Web counts it",
            pct(occupancy),
            "17.9%",
        ));
    }
    if let (Some(sight), Some(exhaustive)) = (a.habitat_sight_coverage, a.habitat_exhaustive_search)
    {
        rows.push((
            "sight coverage, as Habitat-Web counts it",
            pct(sight),
            "70.3%",
        ));
        rows.push((
            "exhaustive search, as Habitat-Web counts it",
            pct(exhaustive),
            "52.1%",
        ));
    }
    rows.extend([
        ("peeks", pct(a.peeks), "13.8%"),
        ("panoramic turns", pct(a.panoramic_turns), "5.1%"),
        ("beeline", pct(a.beeline), "23.6%"),
    ]);
    for (name, ours, theirs) in rows {
        out.push_str(&format!("| {name} | {ours} | {theirs} |\n"));
    }
    out.push_str(
        "\nBoth count as Habitat-Web's behaviour table does (a panoramic turn looks left and right and sees more; strict peeks; beelines of successful episodes over all). The explorer's sight coverage is the exact share of the navigable floor seen. Habitat-Web's is read off Habitat's drawn top-down map: it leaves the border and the squares and lines it draws for the goals, their view points, the start and the shortest path out of the floor, yet counts them once seen, and lets the view through what it paints over walls and objects, so the people's reads high.",
    );
    if a.habitat_sight_coverage.is_some() {
        out.push_str(
            " The rows \"as Habitat-Web counts it\" draw that map pixel for pixel as Habitat does (`homeseek_tasks::HabitatSightCoverage` on a `HabitatMap`), its occupancy coverage the share of that floor the trail crossed: they are the ones to set beside the people's.",
        );
    }
    if a.habitat_occupancy_coverage.is_some() {
        out.push_str(
            " Habitat draws the trail 4 of its pixels wide, a pixel being the home's shorter side over 256: wider in metres in MP3D's larger houses than here, so the occupancy share is read best as the ratio over the shortest paths in the difficulty table.",
        );
    }
    out.push('\n');
    out
}

/// Table rows of the checkpoint selection: policy, epoch, success, SPL
/// and whether it was chosen; empty when no selection ran.
pub fn selection_rows(sel: &PerSource<SelectionCurve>) -> String {
    let mut rows = String::new();
    // The keys' order, as `metrics.json` lists them.
    for (policy, v) in [
        ("explorer", &sel.explorer),
        ("shortest_path", &sel.shortest_path),
    ] {
        for p in &v.curve {
            rows.push_str(&format!(
                "| {policy} | {} | {:.1}% | {:.3} | {} |\n",
                p.epoch,
                100.0 * p.success,
                p.spl,
                if p.epoch == v.chosen_epoch { "yes" } else { "" }
            ));
        }
    }
    rows
}

/// The report's statistics: each seed's imitators with the paired test,
/// the seed-averaged difference with its bootstrap interval, and the same
/// for the secondary mode; empty for files written before them.
pub fn statistics_section(m: &RunMetrics) -> String {
    let Some(cmp) = &m.comparison else {
        return String::new();
    };
    let mut out = String::from("## Statistics (the imitators paired on the same episodes)\n\n");
    out.push_str(&seed_rows(&m.seeds, cmp));
    out.push_str(&format!("\n{}\n\n", cmp.text()));
    if let Some(sec) = &m.secondary {
        let mode = if sec.sampled {
            "sampling their actions"
        } else {
            "acting greedily"
        };
        out.push_str(&format!(
            "### The imitators {mode} (secondary)\n\n| method | episodes | success | SPL | steps |\n|---|---|---|---|---|\n"
        ));
        for (label, a) in [
            ("IL on shortest paths", &sec.aggregate.shortest_path),
            ("IL on explorer demonstrations", &sec.aggregate.explorer),
        ] {
            out.push_str(&format!(
                "| {label} | {} | {:.1}% | {:.3} | {:.1} |\n",
                a.episodes,
                100.0 * a.success,
                a.spl,
                a.steps
            ));
        }
        out.push('\n');
        out.push_str(&seed_rows(&sec.seeds, &sec.comparison));
        out.push_str(&format!("\n{}\n\n", sec.comparison.text()));
    }
    out
}

/// The comparison table's rows of the difficulty baselines (none for files
/// written before them).
fn baseline_rows(m: &RunMetrics) -> String {
    let Some(b) = &m.baselines else {
        return String::new();
    };
    [
        ("blind imitator (baseline)", &b.blind_imitator),
        ("random walker (baseline)", &b.random_walker),
    ]
    .iter()
    .map(|(label, a)| {
        format!(
            "| {label} | {} | {:.1}% | {:.3} | {:.1} | {:.3} |\n",
            a.episodes,
            100.0 * a.success,
            a.spl,
            a.steps,
            a.sight_coverage
        )
    })
    .collect()
}

/// The report's sentence on the difficulty baselines of a run (empty for
/// files written before them): [`baselines_verdict`] of its numbers.
pub fn baselines_text(m: &RunMetrics) -> String {
    let Some(b) = &m.baselines else {
        return String::new();
    };
    baselines_verdict(
        b.blind_imitator.success,
        b.random_walker.success,
        m.table.explorer_demonstrator.success,
    )
}

/// Whether the difficulty baselines (success shares of the blind imitator
/// and the random walker, beside the explorer's, which searches) say the
/// homes need search. The paper's blind agent scores 0.0% and its random
/// one 0.4%: under 2% the baselines fail as those do; at 20% or more, or
/// at a quarter of the explorer's success or more, the homes are too easy
/// for the comparison; in between, some episodes are solved without
/// search.
///
/// ```
/// use homeseek_experiment::baselines_verdict;
/// assert!(baselines_verdict(0.0, 0.01, 0.9).contains("fail as the paper's do"));
/// assert!(baselines_verdict(0.0, 0.08, 0.66).contains("without search"));
/// assert!(baselines_verdict(0.0, 0.2, 0.9).contains("too easy"));
/// assert!(baselines_verdict(0.1, 0.0, 0.3).contains("too easy"));
/// ```
pub fn baselines_verdict(blind: f64, walker: f64, explorer: f64) -> String {
    let best = blind.max(walker);
    let scores = format!(
        "the blind imitator succeeds in {:.1}% and the random walker in {:.1}% (the paper's blind and random agents: 0.0% and 0.4%)",
        100.0 * blind,
        100.0 * walker
    );
    if best < 0.02 {
        format!("The difficulty baselines fail as the paper's do: {scores}.\n\n")
    } else if best >= 0.2 || best >= 0.25 * explorer {
        format!(
            "The difficulty baselines do well: {scores}. These homes are too easy: success here needs little search, \
             so the comparison above says little about learning to search.\n\n"
        )
    } else {
        format!(
            "The difficulty baselines succeed now and then: {scores}. Some episodes are solved without search; \
             read the imitators' numbers against these.\n\n"
        )
    }
}

/// Each unseen episode's success per method, the imitators' averaged over
/// the training seeds when the file has them.
fn episode_success(m: &RunMetrics) -> Vec<PerMethod<f64>> {
    m.episodes
        .iter()
        .enumerate()
        .map(|(k, e)| {
            PerMethod::from_fn(|method| {
                let seeded = |pick: &dyn Fn(&crate::artefacts::SeedResult) -> f64| {
                    m.seeds.iter().map(pick).sum::<f64>() / m.seeds.len() as f64
                };
                match method {
                    Method::IlShortestPath if !m.seeds.is_empty() => {
                        seeded(&|s| s.success.shortest_path.get(k).copied().unwrap_or(0.0))
                    }
                    Method::IlExplorer if !m.seeds.is_empty() => {
                        seeded(&|s| s.success.explorer.get(k).copied().unwrap_or(0.0))
                    }
                    _ => f64::from(e.methods[method].success),
                }
            })
        })
        .collect()
}

/// The explorer demonstrator's mean coverage over the shortest-path
/// demonstrator's on the same episodes (the paper's exploration-vs-
/// shortest-path contrast); NaN when the shortest paths cover nothing.
fn coverage_ratio(m: &RunMetrics, f: impl Fn(&RolloutRecord) -> f32) -> f64 {
    let sum = |method: Method| {
        m.episodes
            .iter()
            .map(|e| f64::from(f(&e.methods[method])))
            .sum::<f64>()
    };
    let shortest = sum(Method::ShortestPathDemonstrator);
    if shortest > 0.0 {
        sum(Method::ExplorerDemonstrator) / shortest
    } else {
        f64::NAN
    }
}

/// The explorer's sight and occupancy coverage over the shortest path's
/// as Habitat-Web counts them, with both means, as rows of the difficulty
/// table; empty for files written before each was measured.
fn habitat_coverage_rows(m: &RunMetrics) -> String {
    let demonstrators = [
        Method::ShortestPathDemonstrator,
        Method::ExplorerDemonstrator,
    ];
    let measured = |f: fn(&RolloutRecord) -> Option<f32>| {
        !m.episodes.is_empty()
            && m.episodes
                .iter()
                .all(|e| demonstrators.iter().all(|&k| f(&e.methods[k]).is_some()))
    };
    let mean = |method: Method, f: fn(&RolloutRecord) -> Option<f32>| {
        m.episodes
            .iter()
            .map(|e| f64::from(f(&e.methods[method]).unwrap_or(0.0)))
            .sum::<f64>()
            / m.episodes.len() as f64
    };
    let row = |what: &str, f: fn(&RolloutRecord) -> Option<f32>, paper: &str| {
        let explorer = mean(Method::ExplorerDemonstrator, f);
        let shortest = mean(Method::ShortestPathDemonstrator, f);
        // Over the same episodes, the ratio of means is `coverage_ratio`'s.
        let ratio = if shortest > 0.0 {
            explorer / shortest
        } else {
            f64::NAN
        };
        format!(
            "| {what} | {ratio:.2}x ({:.1}% vs {:.1}%) | {paper} |\n",
            100.0 * explorer,
            100.0 * shortest,
        )
    };
    let mut out = String::new();
    let occupancy: fn(&RolloutRecord) -> Option<f32> = |e| e.habitat_occupancy_coverage;
    let sight: fn(&RolloutRecord) -> Option<f32> = |e| e.habitat_sight_coverage;
    if measured(occupancy) {
        out.push_str(&row(
            "the same, as Habitat-Web counts occupancy coverage (the trail's share of its drawn map)",
            occupancy,
            "3.9x (17.9% vs 4.6%)",
        ));
    }
    if measured(sight) {
        out.push_str(&row(
            "the same, as Habitat-Web counts sight coverage",
            sight,
            "2.0x (67.7% vs 33.2%)",
        ));
    }
    out
}

/// The episodes' difficulty against MP3D's, and every method's success
/// split by it; empty for files written before difficulty was measured.
pub fn difficulty_section(m: &RunMetrics) -> String {
    let ds: Vec<&homeseek_tasks::Difficulty> = m
        .episodes
        .iter()
        .filter_map(|e| e.difficulty.as_ref())
        .collect();
    if ds.is_empty() || ds.len() != m.episodes.len() {
        return String::new();
    }
    let n = ds.len() as f64;
    let mean =
        |f: &dyn Fn(&homeseek_tasks::Difficulty) -> f64| ds.iter().map(|d| f(d)).sum::<f64>() / n;
    let visible = mean(&|d| f64::from(u8::from(d.visible_from_start)));
    let in_room = mean(&|d| f64::from(u8::from(d.goal_in_start_room)));
    let mut out = format!(
        "## Difficulty of the unseen episodes\n\n| measure | here | MP3D ObjectNav |\n|---|---|---|\n| mean start-to-goal geodesic | {:.2} m | 6.35 m (val_mini) |\n| mean goal instances | {:.1} | 4.7 (val_mini) |\n| a full turn at the start sees a goal | {:.0}% | |\n| the start's room holds a goal | {:.0}% | |\n| success zone, share of the navigable area | {:.2}% | |\n| the explorer's occupancy coverage over the shortest path's | {:.2}x | 3.9x (the paper's people: 17.9% vs 4.6%) |\n| the explorer's sight coverage over the shortest path's | {:.2}x | 2.0x (67.7% vs 33.2%) |\n{}\n",
        mean(&|d| f64::from(d.geodesic_distance)),
        mean(&|d| d.goal_instances as f64),
        100.0 * visible,
        100.0 * in_room,
        100.0 * mean(&|d| f64::from(d.success_zone_share)),
        coverage_ratio(m, |e| e.occupancy_coverage),
        coverage_ratio(m, |e| e.sight_coverage),
        habitat_coverage_rows(m),
    );
    if visible > 0.5 {
        out.push_str(&format!(
            "In {:.0}% of these episodes a goal is in sight from the start: they need little search, and the comparison says little about it.\n\n",
            100.0 * visible
        ));
    }
    let success = episode_success(m);
    out.push_str("Success by difficulty (the imitators averaged over the seeds):\n\n| episodes | group | count |");
    for method in Method::ALL {
        out.push_str(&format!(" {} |", method.label()));
    }
    // The baselines' columns, when every episode has their plays.
    let baselines: Option<Vec<[f64; 2]>> = m
        .episodes
        .iter()
        .map(|e| {
            e.baselines.as_ref().map(|b| {
                [
                    f64::from(b.blind_imitator.success),
                    f64::from(b.random_walker.success),
                ]
            })
        })
        .collect();
    if baselines.is_some() {
        out.push_str(" blind imitator | random walker |");
    }
    let columns = Method::ALL.len() + 3 + if baselines.is_some() { 2 } else { 0 };
    out.push_str(&format!("\n|{}\n", "---|".repeat(columns)));
    type Group<'a> = (
        &'a str,
        &'a str,
        &'a dyn Fn(&homeseek_tasks::Difficulty) -> bool,
    );
    let groups: [Group<'_>; 10] = [
        ("start sees a goal", "yes", &|d| d.visible_from_start),
        ("start sees a goal", "no", &|d| !d.visible_from_start),
        ("start room holds a goal", "yes", &|d| d.goal_in_start_room),
        ("start room holds a goal", "no", &|d| !d.goal_in_start_room),
        ("geodesic", "under 3 m", &|d| d.geodesic_distance < 3.0),
        ("geodesic", "3 to 6 m", &|d| {
            (3.0..6.0).contains(&d.geodesic_distance)
        }),
        ("geodesic", "6 m or more", &|d| d.geodesic_distance >= 6.0),
        ("goal instances", "1", &|d| d.goal_instances == 1),
        ("goal instances", "2", &|d| d.goal_instances == 2),
        ("goal instances", "3 or more", &|d| d.goal_instances >= 3),
    ];
    for (by, group, keep) in groups {
        let members: Vec<usize> = (0..ds.len()).filter(|&k| keep(ds[k])).collect();
        if members.is_empty() {
            continue;
        }
        out.push_str(&format!("| {by} | {group} | {} |", members.len()));
        let share = |f: &dyn Fn(usize) -> f64| {
            members.iter().map(|&k| f(k)).sum::<f64>() / members.len() as f64
        };
        for method in Method::ALL {
            out.push_str(&format!(
                " {:.1}% |",
                100.0 * share(&|k| success[k][method])
            ));
        }
        if let Some(b) = &baselines {
            let (blind, walker) = (share(&|k| b[k][0]), share(&|k| b[k][1]));
            out.push_str(&format!(
                " {:.1}% | {:.1}% |",
                100.0 * blind,
                100.0 * walker
            ));
        }
        out.push('\n');
    }
    out.push('\n');
    out
}

/// A row per training seed: both imitators' success, the discordant
/// episodes and McNemar's p.
fn seed_rows(seeds: &[crate::artefacts::SeedResult], cmp: &crate::PairedComparison) -> String {
    let mut out = String::from(
        "| seed | IL on shortest paths | IL on explorer | only IL on explorer | only IL on shortest paths | McNemar p | chosen epochs (SP, EX) |\n|---|---|---|---|---|---|---|\n",
    );
    for (r, t) in seeds.iter().zip(&cmp.seeds) {
        out.push_str(&format!(
            "| {} | {:.1}% | {:.1}% | {} | {} | {:.3} | {}, {} |\n",
            r.seed,
            100.0 * r.aggregate.shortest_path.success,
            100.0 * r.aggregate.explorer.success,
            t.explorer_only,
            t.shortest_path_only,
            t.p_value,
            r.chosen_epoch.shortest_path,
            r.chosen_epoch.explorer
        ));
    }
    out
}

/// One row of action fractions.
pub fn action_row(label: &str, fractions: &[f64; 6]) -> String {
    let cells: Vec<String> = fractions.iter().map(|f| format!("{f:.3}")).collect();
    format!("| {label} | {} |\n", cells.join(" | "))
}

/// The run folder's `report.md`.
pub fn run_report(c: &ExperimentConfig, m: &RunMetrics) -> String {
    let t = &m.table;
    let finding = finding_text(&t.il_explorer, &t.il_shortest_path);
    let b = |a: &Aggregate| {
        format!(
            "| {:.2} | {:.3} | {:.3} | {:.1} | {:.2} | {:.2} | {:.2} |",
            a.occupancy_coverage,
            a.sight_coverage,
            a.exhaustive_search,
            a.goal_room_time,
            a.peeks,
            a.panoramic_turns,
            a.beeline
        )
    };
    let d = &m.demonstrations;
    let mut out = format!(
        "# homeseek run: {}\n\nTrain homes: {} (seeds from {}), unseen validation homes: {} (seeds from {}), {} rooms, furnished with {}.\n\
         Policy input {}×{} RGB-D + goal mask, {} epochs; the imitators {} in evaluation.\n\n",
        c.name,
        c.train_homes,
        c.train_seed,
        c.val_homes,
        c.val_seed,
        c.rooms,
        c.furniture.label(),
        c.image_size,
        c.image_size,
        c.epochs,
        if c.sample_actions {
            "sample their actions"
        } else {
            "act greedily (argmax)"
        },
    );
    out.push_str("## Training demonstrations (the paper's dataset table)\n\n");
    if let Some(n) = m.human_demonstrations {
        out.push_str(&format!(
            "The explorer's place in this run is taken by {n} human demonstrations (a `homeseek collect export`): \
             below, the training demonstrations, the imitator and the sweep named after the explorer are those people's; \
             the explorer demonstrator row is the explorer itself on the unseen homes, for reference.\n\n"
        ));
    }
    out.push_str(&demonstrations_table(d));
    out.push_str(&explorer_beside_humans(&t.explorer_demonstrator));
    let mut table = table_text_for(t, m.human_demonstrations.is_some());
    table.push_str(&baseline_rows(m));
    out.push_str(&format!("\n## Unseen homes\n\n{table}\n{finding}\n\n"));
    out.push_str(&baselines_text(m));
    out.push_str(&statistics_section(m));
    out.push_str(&difficulty_section(m));
    out.push_str(&format!(
        "## Behaviour metrics (unseen homes)\n\n| method | OC | SC | ES | GRTS | peeks | panoramic | beeline |\n|---|---|---|---|---|---|---|---|\n\
         | IL on shortest paths {}\n| IL on explorer {}\n| shortest-path demonstrator {}\n| explorer demonstrator {}\n\n",
        b(&t.il_shortest_path), b(&t.il_explorer), b(&t.shortest_path_demonstrator), b(&t.explorer_demonstrator),
    ));
    out.push_str(&format!(
        "## Actions (fraction of all steps)\n\n| method | {} |\n|---|---|---|---|---|---|---|\n",
        ACTION_NAMES.join(" | ")
    ));
    for (method, fractions) in m.actions.iter() {
        out.push_str(&action_row(method.label(), fractions));
    }
    out.push_str(&action_row(
        "training demonstrations: shortest paths",
        &d.shortest_path.actions,
    ));
    out.push_str(&action_row(
        "training demonstrations: explorer",
        &d.explorer.actions,
    ));
    let sel = selection_rows(&m.selection);
    if !sel.is_empty() {
        out.push_str("\n## Checkpoint selection (further unseen homes)\n\n| policy | epoch | success | SPL | chosen |\n|---|---|---|---|---|\n");
        out.push_str(&sel);
    }
    if !m.sweep.is_empty() {
        out.push_str("\n## Success against dataset size (unseen homes)\n\n| fraction | explorer demonstrations | steps | IL on explorer | shortest-path demonstrations | IL on shortest paths |\n|---|---|---|---|---|---|\n");
        for p in &m.sweep {
            out.push_str(&format!(
                "| {:?} | {} | {} | {:.1}% | {} | {:.1}% |\n",
                p.fraction,
                p.explorer.episodes,
                p.explorer.steps,
                100.0 * p.il_explorer.success,
                p.shortest_path.episodes,
                100.0 * p.il_shortest_path.success,
            ));
        }
    }
    out.push_str(&trajectories_section(
        "one episode per unseen home",
        "goal objects",
        &m.trajectories,
    ));
    out
}

/// The report's maps: a heading, the colours' legend (`gold` says what the
/// gold marks are) and a link per map; empty without maps.
pub(crate) fn trajectories_section(
    heading: &str,
    gold: &str,
    trajectories: &[crate::artefacts::TrajectoryRecord],
) -> String {
    if trajectories.is_empty() {
        return String::new();
    }
    let mut out = format!(
        "\n## Trajectories ({heading})\n\nRed: IL on shortest paths; blue: IL on explorer demonstrations; orange: the shortest-path demonstrator; green: the explorer. Black: start; gold: {gold}; grey: navigable.\n\n"
    );
    for tr in trajectories {
        out.push_str(&format!(
            "![{} episode {}]({})\n",
            tr.scene, tr.episode, tr.figure
        ));
    }
    out
}
