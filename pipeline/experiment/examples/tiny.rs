//! A two-home experiment through the library: a quick preset shrunk to
//! seconds, its progress on stderr and its table on stdout.
//!
//! `cargo run --release -p homeseek-experiment --example tiny`

use homeseek_experiment::{Event, ExperimentConfig, Preset, run, table_text};

fn main() -> Result<(), homeseek_experiment::ExperimentError> {
    let mut config = ExperimentConfig::preset(Preset::Quick);
    config.name = "tiny".into();
    config.train_homes = 1;
    config.val_homes = 1;
    config.demos_per_home = 3;
    config.val_episodes_per_home = 2;
    config.image_size = 16;
    config.epochs = 2;
    config.select_homes = 0;
    config.policy.cnn_channels = vec![8];
    config.policy.cnn_groups = 4;
    config.policy.visual_features = 16;
    config.policy.hidden = 32;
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
