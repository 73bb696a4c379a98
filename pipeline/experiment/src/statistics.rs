//! Statistics that can tell: the two imitators on the same episodes, the
//! paired success difference averaged over training seeds with a
//! bootstrap confidence interval over homes, and an exact paired test per
//! seed.
//!
//! Episodes of one home are not independent (the same layout, the same
//! furniture), so the bootstrap resamples whole homes, as a cluster
//! bootstrap does; the per-seed test is McNemar's exact test on the
//! episodes where exactly one imitator succeeds.

use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::{ExperimentError, Result};

/// Resamples of the bootstrap in every run (enough that the 95% interval's
/// ends move by well under a percentage point from one seed to another).
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;

/// The fewest homes whose bootstrap interval may decide a verdict: with
/// fewer clusters the percentile interval is too narrow to trust (it can
/// exclude 0 on a handful of episodes), so the verdict is that the run
/// cannot tell.
pub const MIN_HOMES: usize = 10;

/// The seed of the bootstrap's resampling (fixed: a run's statistics are
/// deterministic).
pub const BOOTSTRAP_SEED: u64 = 0x5eed_b007;

/// One training seed's imitators on the same episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedTest {
    /// The training seed (data order and initial weights).
    pub seed: u64,
    /// Episodes both played.
    pub episodes: usize,
    /// Episodes IL on the explorer completed.
    pub explorer_successes: usize,
    /// Episodes IL on shortest paths completed.
    pub shortest_path_successes: usize,
    /// Episodes only IL on the explorer completed.
    pub explorer_only: usize,
    /// Episodes only IL on shortest paths completed.
    pub shortest_path_only: usize,
    /// McNemar's exact two-sided p-value on the discordant episodes.
    pub p_value: f64,
}

/// What the statistics say of the paper's finding (IL on human-like
/// demonstrations beats IL on shortest paths).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The whole interval lies above 0: IL on the explorer is better.
    Holds,
    /// The whole interval lies below 0: IL on shortest paths is better.
    Contradicted,
    /// The interval holds 0, or there are fewer than [`MIN_HOMES`] homes:
    /// these episodes cannot tell.
    CannotTell,
}

/// The seed-averaged paired comparison of IL on the explorer against IL on
/// shortest paths.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedComparison {
    /// Mean over episodes of (explorer's success - shortest paths'
    /// success), each averaged over the seeds: a share, -1 to 1.
    pub difference: f64,
    /// Its confidence interval by the bootstrap over homes.
    pub interval: [f64; 2],
    /// The interval's level (0.95).
    pub level: f64,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Homes resampled.
    pub homes: usize,
    /// Episodes per seed.
    pub episodes: usize,
    /// One exact paired test per seed.
    pub seeds: Vec<SeedTest>,
    /// What the interval says.
    pub verdict: Verdict,
}

/// Both imitators' successes (0 or 1 each) on the same episodes under one
/// training seed: `(seed, explorer's, shortest paths')`.
pub type SeedOutcomes = (u64, Vec<f64>, Vec<f64>);

impl PairedComparison {
    /// Compares the imitators: `homes[i]` is episode `i`'s home, and every
    /// seed's outcomes list the same episodes in the same order. The
    /// interval is the bootstrap's percentile interval at `level` from
    /// `resamples` resamples of the homes (drawn from `rng_seed`).
    ///
    /// ```
    /// use homeseek_experiment::{PairedComparison, Verdict};
    ///
    /// // Ten homes of two episodes: IL on the explorer wins 12 of 20, loses 1.
    /// let homes: Vec<String> = (0..20).map(|i| format!("home {}", i / 2)).collect();
    /// let explorer: Vec<f64> = (0..20).map(|i| if i % 5 == 4 { 0.0 } else { 1.0 }).collect();
    /// let shortest: Vec<f64> = (0..20).map(|i| if i % 4 == 0 { 1.0 } else { 0.0 }).collect();
    /// let c = PairedComparison::of(&homes, &[(0, explorer, shortest)], 0.95, 2000, 1)?;
    /// assert!((c.difference - 11.0 / 20.0).abs() < 1e-12);
    /// assert_eq!(c.seeds[0].explorer_only, 12);
    /// assert_eq!(c.verdict, Verdict::Holds);
    /// // Three homes cannot decide, whatever the interval says.
    /// let few = PairedComparison::of(&homes[..6], &[(0, vec![1.0; 6], vec![0.0; 6])], 0.95, 2000, 1)?;
    /// assert_eq!(few.verdict, Verdict::CannotTell);
    /// # Ok::<(), homeseek_experiment::ExperimentError>(())
    /// ```
    pub fn of<S: AsRef<str>>(
        homes: &[S],
        seeds: &[SeedOutcomes],
        level: f64,
        resamples: usize,
        rng_seed: u64,
    ) -> Result<PairedComparison> {
        let bad =
            |problem: String| ExperimentError::Mismatch(format!("paired comparison: {problem}"));
        if homes.is_empty() || seeds.is_empty() || resamples == 0 {
            return Err(bad("no episodes, seeds or resamples".into()));
        }
        if !(level > 0.0 && level < 1.0) {
            return Err(bad(format!("level {level} must lie in (0, 1)")));
        }
        let n = homes.len();
        let mut tests = Vec::new();
        let mut mean_diff = vec![0.0; n];
        for (seed, ex, sp) in seeds {
            if ex.len() != n || sp.len() != n {
                return Err(bad(format!(
                    "seed {seed}: {} and {} outcomes for {n} episodes",
                    ex.len(),
                    sp.len()
                )));
            }
            if let Some(x) = ex.iter().chain(sp).find(|x| **x != 0.0 && **x != 1.0) {
                return Err(bad(format!("seed {seed}: success {x} is not 0 or 1")));
            }
            for (d, (a, b)) in mean_diff.iter_mut().zip(ex.iter().zip(sp)) {
                *d += (a - b) / seeds.len() as f64;
            }
            let count = |f: &dyn Fn(f64, f64) -> bool| {
                ex.iter().zip(sp).filter(|(a, b)| f(**a, **b)).count()
            };
            let (b, c) = (count(&|a, s| a > s), count(&|a, s| s > a));
            tests.push(SeedTest {
                seed: *seed,
                episodes: n,
                explorer_successes: count(&|a, _| a == 1.0),
                shortest_path_successes: count(&|_, s| s == 1.0),
                explorer_only: b,
                shortest_path_only: c,
                p_value: mcnemar_exact(b as u64, c as u64),
            });
        }
        // Episodes by home, homes in order of first appearance.
        let mut names: Vec<&str> = Vec::new();
        let mut clusters: Vec<(f64, usize)> = Vec::new();
        for (h, d) in homes.iter().zip(&mean_diff) {
            let k = match names.iter().position(|x| *x == h.as_ref()) {
                Some(k) => k,
                None => {
                    names.push(h.as_ref());
                    clusters.push((0.0, 0));
                    clusters.len() - 1
                }
            };
            clusters[k].0 += d;
            clusters[k].1 += 1;
        }
        let difference = mean_diff.iter().sum::<f64>() / n as f64;
        let interval = bootstrap_interval(&clusters, level, resamples, rng_seed);
        let verdict = if clusters.len() < MIN_HOMES {
            Verdict::CannotTell
        } else if interval[0] > 0.0 {
            Verdict::Holds
        } else if interval[1] < 0.0 {
            Verdict::Contradicted
        } else {
            Verdict::CannotTell
        };
        Ok(PairedComparison {
            difference,
            interval,
            level,
            resamples,
            homes: clusters.len(),
            episodes: n,
            seeds: tests,
            verdict,
        })
    }

    /// The finding in a sentence: the difference with its interval, what
    /// it says of the paper's, and the per-seed tests.
    ///
    /// ```
    /// use homeseek_experiment::PairedComparison;
    ///
    /// let c = PairedComparison::of(&["a", "b"], &[(7, vec![1.0, 0.0], vec![0.0, 1.0])], 0.95, 100, 1)?;
    /// let s = c.text();
    /// assert!(s.contains("cannot tell") && s.contains("too few homes"), "{s}");
    /// assert!(s.contains("seed 7: 1 vs 1 discordant episodes, p = 1.000"), "{s}");
    /// # Ok::<(), homeseek_experiment::ExperimentError>(())
    /// ```
    pub fn text(&self) -> String {
        let verdict = match self.verdict {
            Verdict::Holds => {
                "the paper's finding holds here: IL on explorer demonstrations beats IL on shortest paths".to_string()
            }
            Verdict::Contradicted => {
                "the paper's finding fails here: IL on shortest paths beats IL on explorer demonstrations".to_string()
            }
            Verdict::CannotTell if self.homes < MIN_HOMES => format!(
                "{TOO_FEW_HOMES}, so these episodes cannot tell whether the paper's finding holds"
            ),
            Verdict::CannotTell => {
                "these episodes cannot tell whether the paper's finding holds: the interval includes no difference".to_string()
            }
        };
        self.sentence("Success", &verdict)
    }

    /// The comparison of a share other than success in a sentence, for
    /// a stage of the task both imitators may reach without succeeding
    /// (`what` completes "IL on explorer demonstrations ... more often",
    /// e.g. `"picks the object up"`); `measure` names the share.
    ///
    /// ```
    /// use homeseek_experiment::PairedComparison;
    ///
    /// let homes: Vec<String> = (0..20).map(|i| format!("home {}", i / 2)).collect();
    /// let c = PairedComparison::of(&homes, &[(0, vec![1.0; 20], vec![0.0; 20])], 0.95, 500, 1)?;
    /// let s = c.text_of("The share of episodes where the object was picked up", "picks the object up");
    /// assert!(s.starts_with("The share of episodes where the object was picked up of IL on explorer"), "{s}");
    /// assert!(s.contains("IL on explorer demonstrations picks the object up more often"), "{s}");
    /// # Ok::<(), homeseek_experiment::ExperimentError>(())
    /// ```
    pub fn text_of(&self, measure: &str, what: &str) -> String {
        let verdict = match self.verdict {
            Verdict::Holds => {
                format!("IL on explorer demonstrations {what} more often than IL on shortest paths")
            }
            Verdict::Contradicted => {
                format!("IL on shortest paths {what} more often than IL on explorer demonstrations")
            }
            Verdict::CannotTell if self.homes < MIN_HOMES => {
                format!(
                    "{TOO_FEW_HOMES}, so these episodes cannot tell which imitator {what} more often"
                )
            }
            Verdict::CannotTell => format!(
                "these episodes cannot tell which imitator {what} more often: the interval includes no difference"
            ),
        };
        self.sentence(measure, &verdict)
    }

    /// `measure` of IL on the explorer minus IL on shortest paths, with
    /// its interval, `verdict`, and the per-seed tests.
    fn sentence(&self, measure: &str, verdict: &str) -> String {
        let pct = |x: f64| format!("{:+.1}", 100.0 * x);
        let tests: Vec<String> = self
            .seeds
            .iter()
            .map(|t| {
                format!(
                    "seed {}: {} vs {} discordant episodes, p = {:.3}",
                    t.seed, t.explorer_only, t.shortest_path_only, t.p_value
                )
            })
            .collect();
        format!(
            "{measure} of IL on explorer demonstrations minus IL on shortest paths, paired on the same {} episodes and averaged over {} training seed{}: \
             {} points ({:.0}% interval {} to {}, bootstrap over {} homes, {} resamples): {verdict}. \
             McNemar's exact test per seed ({}).",
            self.episodes,
            self.seeds.len(),
            if self.seeds.len() == 1 { "" } else { "s" },
            pct(self.difference),
            100.0 * self.level,
            pct(self.interval[0]),
            pct(self.interval[1]),
            self.homes,
            self.resamples,
            tests.join("; ")
        )
    }
}

/// Why a comparison of fewer than [`MIN_HOMES`] homes decides nothing.
const TOO_FEW_HOMES: &str = "too few homes for the bootstrap to decide (under 10)";

/// Wilson's score interval of a success share `share` over `n` episodes at
/// 95% (z = 1.96): an interval that stays inside [0, 1] and is not empty at
/// 0 or n successes, for error bars; `[0, 1]` when `n` is 0.
///
/// ```
/// use homeseek_experiment::wilson_interval;
/// // 0 of 10: the upper end is z^2 / (n + z^2).
/// let [lo, hi] = wilson_interval(0.0, 10);
/// assert!(lo.abs() < 1e-12 && (hi - 3.8416 / 13.8416).abs() < 1e-9);
/// ```
pub fn wilson_interval(share: f64, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (z, n) = (1.96f64, n as f64);
    let p = share.clamp(0.0, 1.0);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// McNemar's exact test: the two-sided binomial p-value of `b` episodes
/// won by one method and `c` by the other when either is as likely
/// (1 when there are none).
///
/// ```
/// use homeseek_experiment::mcnemar_exact;
/// // 0 vs 6: 2 * (1/2)^6.
/// assert!((mcnemar_exact(0, 6) - 2.0 / 64.0).abs() < 1e-12);
/// assert_eq!(mcnemar_exact(3, 3), 1.0);
/// ```
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    // Sum the binomial tail in logs (n may be a few thousand).
    let ln_choose = |k: u64| ln_factorial(n) - ln_factorial(k) - ln_factorial(n - k);
    let tail: f64 = (0..=b.min(c))
        .map(|k| (ln_choose(k) - n as f64 * core::f64::consts::LN_2).exp())
        .sum();
    (2.0 * tail).min(1.0)
}

fn ln_factorial(n: u64) -> f64 {
    (2..=n).map(|k| (k as f64).ln()).sum()
}

/// The percentile interval of the mean over episodes when whole clusters
/// (`(sum of the cluster's values, its episodes)`) are resampled with
/// replacement: the smallest resampled means at or above the
/// `(1 - level) / 2` and `(1 + level) / 2` shares of the resamples.
pub(crate) fn bootstrap_interval(
    clusters: &[(f64, usize)],
    level: f64,
    resamples: usize,
    rng_seed: u64,
) -> [f64; 2] {
    let mut means = bootstrap_means(clusters, resamples, rng_seed);
    means.sort_by(f64::total_cmp);
    let at = |p: f64| {
        let k = ((p * resamples as f64).ceil() as usize).clamp(1, resamples) - 1;
        means[k]
    };
    [at((1.0 - level) / 2.0), at((1.0 + level) / 2.0)]
}

/// The resampled means, in draw order.
pub(crate) fn bootstrap_means(
    clusters: &[(f64, usize)],
    resamples: usize,
    rng_seed: u64,
) -> Vec<f64> {
    let h = clusters.len() as u64;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(rng_seed);
    (0..resamples)
        .map(|_| {
            let (mut sum, mut count) = (0.0, 0usize);
            for _ in 0..h {
                // Lemire's multiply: uniform in 0..h up to 2^-64 bias.
                let k = ((rng.next_u64() as u128 * h as u128) >> 64) as usize;
                sum += clusters[k].0;
                count += clusters[k].1;
            }
            sum / count.max(1) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Homes A (two episodes, differences 1 and 1), B (one, 0) and C (one,
    /// -1). The 27 equally likely draws of three homes give, by hand:
    /// mean -1 (1 draw), -2/3 (3), -1/3 (3), 0 (4), 1/4 (6), 1/2 (3),
    /// 3/5 (3), 4/5 (3) and 1 (1).
    const CLUSTERS: [(f64, usize); 3] = [(2.0, 2), (0.0, 1), (-1.0, 1)];

    #[test]
    fn the_bootstrap_matches_the_distribution_worked_by_hand() {
        let means = bootstrap_means(&CLUSTERS, 40_000, 3);
        let share = |f: &dyn Fn(f64) -> bool| {
            means.iter().filter(|m| f(**m)).count() as f64 / means.len() as f64
        };
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        for (value, draws) in [
            (-1.0, 1.0),
            (-2.0 / 3.0, 3.0),
            (-1.0 / 3.0, 3.0),
            (0.0, 4.0),
            (0.25, 6.0),
            (0.5, 3.0),
            (0.6, 3.0),
            (0.8, 3.0),
            (1.0, 1.0),
        ] {
            let p = share(&|m| near(m, value));
            assert!(
                (p - draws / 27.0).abs() < 0.01,
                "{value}: {p} vs {draws}/27"
            );
        }
        // Every resampled mean is one of the nine.
        assert!(means.iter().all(|m| {
            [-1.0, -2.0 / 3.0, -1.0 / 3.0, 0.0, 0.25, 0.5, 0.6, 0.8, 1.0]
                .iter()
                .any(|v| near(*m, *v))
        }));
        // The 80% interval: the 10th percentile is -2/3 (cumulative 4/27 =
        // 0.148 >= 0.1 > 1/27), the 90th is 4/5 (26/27 >= 0.9 > 23/27).
        let [lo, hi] = bootstrap_interval(&CLUSTERS, 0.8, 40_000, 3);
        assert!(near(lo, -2.0 / 3.0) && near(hi, 0.8), "{lo} {hi}");
        // The 95% interval spans all of it.
        assert_eq!(bootstrap_interval(&CLUSTERS, 0.95, 40_000, 3), [-1.0, 1.0]);
        // Deterministic.
        assert_eq!(
            bootstrap_means(&CLUSTERS, 50, 9),
            bootstrap_means(&CLUSTERS, 50, 9)
        );
    }

    #[test]
    fn wilson_matches_the_interval_worked_by_hand() {
        // 5 of 10: centre 0.5, half width 1.96 sqrt(0.025 + 0.009604) / 1.38416.
        let [lo, hi] = wilson_interval(0.5, 10);
        let half = 1.96 * (0.025f64 + 0.009604).sqrt() / 1.38416;
        assert!((lo - (0.5 - half)).abs() < 1e-9 && (hi - (0.5 + half)).abs() < 1e-9);
        assert!((lo - 0.2366).abs() < 1e-4 && (hi - 0.7634).abs() < 1e-4);
        // All successes mirror none.
        let [a, b] = wilson_interval(1.0, 10);
        assert!((a - (1.0 - 3.8416 / 13.8416)).abs() < 1e-9 && b == 1.0);
        assert_eq!(wilson_interval(0.3, 0), [0.0, 1.0]);
    }

    #[test]
    fn mcnemar_matches_the_binomial_worked_by_hand() {
        // 1 vs 5: n = 6, P(X <= 1) = (1 + 6) / 64, doubled.
        assert!((mcnemar_exact(1, 5) - 14.0 / 64.0).abs() < 1e-12);
        assert!((mcnemar_exact(5, 1) - 14.0 / 64.0).abs() < 1e-12);
        // 2 vs 10: (1 + 12 + 66) / 4096, doubled.
        assert!((mcnemar_exact(2, 10) - 158.0 / 4096.0).abs() < 1e-12);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        assert_eq!(mcnemar_exact(0, 1), 1.0);
        // Large counts stay finite and tiny.
        let p = mcnemar_exact(100, 400);
        assert!(p > 0.0 && p < 1e-30, "{p}");
    }

    #[test]
    fn seeds_average_per_episode_and_homes_are_clusters() {
        let homes = ["a", "a", "b", "c"];
        // Seed 1: differences 1, 1, 0, -1; seed 2: 0, 1, 0, -1. Averaged:
        // 0.5, 1, 0, -1; the mean is 0.125.
        let seeds = [
            (1, vec![1.0, 1.0, 0.0, 0.0], vec![0.0, 0.0, 0.0, 1.0]),
            (2, vec![0.0, 1.0, 1.0, 0.0], vec![0.0, 0.0, 1.0, 1.0]),
        ];
        let c = PairedComparison::of(&homes, &seeds, 0.95, 1000, 1).unwrap();
        assert!((c.difference - 0.125).abs() < 1e-12);
        assert_eq!((c.homes, c.episodes), (3, 4));
        assert_eq!(c.seeds[0].explorer_only, 2);
        assert_eq!(c.seeds[1].shortest_path_only, 1);
        assert_eq!(c.seeds[1].explorer_successes, 2);
        assert!((c.seeds[0].p_value - mcnemar_exact(2, 1)).abs() < 1e-12);
        assert_eq!(c.verdict, Verdict::CannotTell);
        // Bad input names the problem.
        let e =
            PairedComparison::of(&homes, &[(3, vec![1.0], vec![0.0])], 0.95, 10, 1).unwrap_err();
        assert!(e.to_string().contains("seed 3"), "{e}");
        let e =
            PairedComparison::of(&["a"], &[(3, vec![0.5], vec![0.0])], 0.95, 10, 1).unwrap_err();
        assert!(e.to_string().contains("not 0 or 1"), "{e}");
        assert!(PairedComparison::of(&["a"], &[(3, vec![1.0], vec![0.0])], 1.5, 10, 1).is_err());
    }

    #[test]
    fn a_clear_loss_is_a_contradiction() {
        let homes: Vec<String> = (0..20).map(|i| format!("h{}", i / 2)).collect();
        let c = PairedComparison::of(&homes, &[(0, vec![0.0; 20], vec![1.0; 20])], 0.95, 500, 2)
            .unwrap();
        assert_eq!(c.verdict, Verdict::Contradicted);
        assert_eq!(c.interval, [-1.0, -1.0]);
        assert!(c.text().contains("fails"));
    }
}
