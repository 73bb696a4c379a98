//! `homeseek`: the command-line front end of the homeseek workspace.
//!
//! Every subcommand prints a human summary, or one JSON document with
//! `--json`; long work shows a progress bar on stderr.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

// Training allocates activations of tens of MiB every step; an allocator
// that keeps freed memory for reuse avoids mapping, faulting in and
// unmapping them each time (15% of a training step on one thread, more on
// two, where every unmap interrupts the other core).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Every line the commands print goes through here instead of std's
/// `println!`, which panics when stdout is a closed pipe. A closed pipe (the
/// reader, such as `head`, has what it wanted) ends the program quietly with
/// success, as in any Unix tool; any other write error is reported.
macro_rules! println {
    () => {
        $crate::print_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::print_line(format_args!($($arg)*))
    };
}

fn print_line(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let written = out
        .write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    match written {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => {
            eprintln!("error: writing to stdout: {e}");
            std::process::exit(1);
        }
    }
}

mod collect;
mod episodes;
mod experiment;
mod figures;
mod http;
mod layout;
mod learning;
mod nav;
mod render;
mod report;
mod scene;
mod tools;
mod view;

#[derive(Parser)]
#[command(
    name = "homeseek",
    version,
    about = "Simulate indoor homes, collect demonstrations, train and evaluate embodied agents."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate, inspect and convert scenes.
    #[command(subcommand)]
    Scene(scene::SceneCommand),
    /// Build navmeshes and export them.
    #[command(subcommand)]
    Navmesh(nav::NavmeshCommand),
    /// Query navmeshes: exact shortest paths.
    #[command(subcommand)]
    Nav(nav::NavCommand),
    /// Render RGB, depth and semantic images from an agent's camera.
    Render(render::RenderArgs),
    /// Generate task episodes (Habitat's json.gz layout).
    #[command(subcommand)]
    Episodes(episodes::EpisodesCommand),
    /// Generate demonstrations (`reference_replay`) for episodes.
    #[command(subcommand)]
    Demos(episodes::DemosCommand),
    /// The paper's experiment end to end: homes, episodes, demonstrations,
    /// imitation learning on each, evaluation on unseen homes, report.
    Run(experiment::RunArgs),
    /// Train a policy by behaviour cloning on a demonstration dataset.
    Train(learning::TrainArgs),
    /// Evaluate a checkpoint on an episode dataset (Habitat's measures).
    Eval(learning::EvalArgs),
    /// Step a demonstration dataset through the Env: divergences, then its
    /// behaviour beside the paper's people.
    Replay(tools::ReplayArgs),
    /// The browser client, served locally: play a scene's episodes from
    /// the keyboard, replay recordings beside a top-down map.
    View(view::ViewArgs),
    /// A crowdsourcing study: create it from episodes, serve it to
    /// participants (MTurk, Prolific, invite links), review, export.
    #[command(subcommand)]
    Collect(collect::CollectCommand),
    /// Quick single-thread throughput of each layer, as JSON.
    Bench(tools::BenchArgs),
    /// A Markdown report with figures from one or more run folders.
    Report(report::ReportArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Scene(c) => scene::run(c),
        Command::Navmesh(c) => nav::run_navmesh(c),
        Command::Nav(c) => nav::run_nav(c),
        Command::Render(a) => render::run(a),
        Command::Episodes(c) => episodes::run_episodes(c),
        Command::Demos(c) => episodes::run_demos(c),
        Command::Run(a) => experiment::run(a),
        Command::Train(a) => learning::train(a),
        Command::Eval(a) => learning::eval(a),
        Command::Replay(a) => tools::replay(a),
        Command::View(a) => view::view(a),
        Command::Collect(c) => collect::run(c),
        Command::Bench(a) => tools::bench(a),
        Command::Report(a) => report::report(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::Parser;

    /// Words of one shell command (single and double quotes group words).
    fn words(cmd: &str) -> Vec<String> {
        let (mut out, mut cur, mut quote) = (Vec::new(), String::new(), None);
        for ch in cmd.chars() {
            match (quote, ch) {
                (None, '\'' | '"') => quote = Some(ch),
                (Some(q), c) if c == q => quote = None,
                (None, c) if c.is_whitespace() => {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                }
                (_, c) => cur.push(c),
            }
        }
        if !cur.is_empty() {
            out.push(cur);
        }
        out
    }

    /// Every `homeseek ...` command in the READMEs' `sh` blocks parses with
    /// the binary's own argument parser: a renamed flag or subcommand fails
    /// here instead of in a reader's terminal.
    #[test]
    fn the_readmes_commands_parse() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
        let mut readmes = vec![std::path::PathBuf::from(root).join("README.md")];
        for dir in std::fs::read_dir(root).unwrap().flatten() {
            let r = dir.path().join("README.md");
            if r.is_file() {
                readmes.push(r);
            }
        }
        let (mut checked, mut bad) = (0, Vec::new());
        for readme in &readmes {
            let text = std::fs::read_to_string(readme).unwrap();
            let mut in_sh = false;
            for line in text.lines() {
                let t = line.trim();
                if t.starts_with("```") {
                    in_sh = !in_sh && (t == "```sh" || t == "```bash");
                    continue;
                }
                if !in_sh {
                    continue;
                }
                let code = t.split(" #").next().unwrap_or("");
                for part in code.split(['|', ';']).flat_map(|p| p.split("&&")) {
                    let part = part.split(['>', '<']).next().unwrap_or("").trim();
                    let args = if let Some(rest) = part.strip_prefix("homeseek ") {
                        rest
                    } else if let Some(rest) =
                        part.strip_prefix("cargo run --release --bin homeseek -- ")
                    {
                        rest
                    } else {
                        continue;
                    };
                    let argv = std::iter::once("homeseek".to_string()).chain(words(args));
                    checked += 1;
                    if let Err(e) = Cli::try_parse_from(argv) {
                        bad.push(format!("{}: `{part}`: {}", readme.display(), e.kind()));
                    }
                }
            }
        }
        assert!(
            checked >= 20,
            "only {checked} commands found in the READMEs"
        );
        assert!(
            bad.is_empty(),
            "README commands that do not parse:\n{}",
            bad.join("\n")
        );
    }
}
