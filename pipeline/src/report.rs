//! `homeseek report RUN...`: a Markdown summary of one or more run folders
//! (the comparison table, behaviour metrics, success against demonstration
//! count) and PNG figures (episode-length histograms, success and SPL bars).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::render::write_png;

#[derive(Args)]
pub struct ReportArgs {
    /// Run folders (each with `metrics.json`).
    #[arg(required = true)]
    runs: Vec<PathBuf>,
    /// Output folder for `report.md` and the figures.
    #[arg(long, default_value = "runs/report")]
    out: PathBuf,
}

const METHODS: [(&str, &str, [u8; 3]); 4] = [
    ("il_shortest_path", "IL on shortest paths", [214, 39, 40]),
    (
        "il_explorer",
        "IL on explorer demonstrations",
        [31, 119, 180],
    ),
    (
        "shortest_path_demonstrator",
        "shortest-path demonstrator",
        [255, 127, 14],
    ),
    (
        "explorer_demonstrator",
        "explorer demonstrator",
        [44, 160, 44],
    ),
];

/// A white canvas with bars; no text (the Markdown carries the labels).
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Canvas {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }
    fn rect(&mut self, x0: usize, y0: usize, x1: usize, y1: usize, c: [u8; 3]) {
        for y in y0.min(self.h)..y1.min(self.h) {
            for x in x0.min(self.w)..x1.min(self.w) {
                self.px[(y * self.w + x) * 3..][..3].copy_from_slice(&c);
            }
        }
    }
    /// Grouped bars: `groups[g][k]` in [0, 1] (k: method), bottom axis.
    fn bars(&mut self, groups: &[Vec<f64>]) {
        let (w, h) = (self.w, self.h);
        let (left, bottom, top) = (20, h - 20, 10);
        self.rect(left, bottom, w - 10, bottom + 2, [0, 0, 0]);
        let gw = (w - left - 10) / groups.len().max(1);
        for (g, vals) in groups.iter().enumerate() {
            let bw = (gw * 8 / 10) / vals.len().max(1);
            for (k, v) in vals.iter().enumerate() {
                let x0 = left + g * gw + gw / 10 + k * bw;
                let hpx = ((bottom - top) as f64 * v.clamp(0.0, 1.0)) as usize;
                self.rect(
                    x0,
                    bottom - hpx,
                    x0 + bw.saturating_sub(1),
                    bottom,
                    METHODS[k].2,
                );
            }
        }
    }
    fn save(&self, path: &Path) -> Result<()> {
        write_png(
            path,
            self.w as u32,
            self.h as u32,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &self.px,
        )
    }
}

pub fn report(a: ReportArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut md = String::from("# homeseek report\n\n");
    md.push_str("Colours in the figures: red IL on shortest paths, blue IL on explorer demonstrations, orange the shortest-path demonstrator, green the explorer.\n\n");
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
