//! The tiny preset through the library: every stage in seconds, its
//! progress on stderr and its table on stdout.
//!
//! `cargo run --release -p homeseek-experiment --example tiny`

use homeseek_experiment::{Event, ExperimentConfig, Preset, run, table_text};

fn main() -> Result<(), homeseek_experiment::ExperimentError> {
    let config = ExperimentConfig::preset(Preset::Tiny);
    let results = run(&config, &|e: Event<'_>| match e {
        Event::Note(line) => eprintln!("{line}"),
        Event::Epoch {
            stage,
            epoch,
            loss,
            accuracy,
        } => eprintln!("{stage}: epoch {epoch}, loss {loss:.3}, accuracy {accuracy:.3}"),
        _ => {}
    })?;
    print!("{}", table_text(results.table()));
    Ok(())
}
