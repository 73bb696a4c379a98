//! Trains a small blind GRU policy by behaviour cloning to copy a fixed
//! action sequence, checkpoints it and loads it back:
//! `cargo run --release -p homeseek-learn --example behaviour_cloning`.

use homeseek_learn::{
    Policy, PolicyConfig, PolicyInput, Tensor, Trainer, TrainerConfig, Trajectory,
};
use rand_core::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A blind policy: GPS, compass and the previous action only.
    let config = PolicyConfig {
        rgb: false,
        depth: false,
        semantic_mask: false,
        goal_categories: 0,
        hidden: 32,
        layers: 1,
        ..PolicyConfig::objectnav()
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    let mut policy = Policy::<f32>::new(&config, &mut rng)?;
    // One 24-step demonstration: forward, forward, turn left, repeated.
    let steps = 24;
    let labels: Vec<usize> = (0..steps).map(|t| if t % 3 == 2 { 2 } else { 1 }).collect();
    let mut prev = vec![config.actions];
    prev.extend(&labels[..steps - 1]);
    let mut masks = vec![1.0; steps];
    masks[0] = 0.0;
    let gps: Vec<f32> = (0..steps).flat_map(|t| [t as f32 * 0.25, 0.0]).collect();
    let demo = Trajectory {
        input: PolicyInput {
            steps,
            envs: 1,
            rgb: None,
            depth: None,
            semantic_mask: None,
            gps: Some(Tensor::from_vec(vec![steps, 2], gps)?),
            compass: Some(vec![0.0; steps]),
            goal: None,
            prev_action: prev,
            instruction: None,
            masks,
        },
        labels,
        weights: vec![1.0; steps],
    };
    let mut trainer = Trainer::new(TrainerConfig {
        chunk: 8,
        envs: 1,
        lr: 1e-2,
        ..TrainerConfig::default()
    })?;
    for epoch in 0..60 {
        let s = trainer.train_epoch(&mut policy, std::slice::from_ref(&demo))?;
        if epoch % 20 == 19 {
            println!(
                "epoch {}: loss {:.3}, accuracy {:.2}",
                epoch + 1,
                s.loss,
                s.accuracy
            );
        }
    }
    let ckpt = trainer.checkpoint(&policy)?;
    let back = Trainer::load_policy(&ckpt)?;
    assert_eq!(back.config(), policy.config());
    println!("checkpoint: {} bytes of safetensors", ckpt.tensors.len());
    Ok(())
}
