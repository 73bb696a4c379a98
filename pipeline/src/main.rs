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

mod episodes;
mod experiment;
mod figures;
mod learning;
mod nav;
mod render;
mod report;
mod scene;
mod tools;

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
    /// Step a demonstration dataset through the Env and report divergences.
    Replay(tools::ReplayArgs),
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
