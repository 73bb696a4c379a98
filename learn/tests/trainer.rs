//! Behaviour cloning end to end: a policy memorises a set of sequences, and
//! training resumes from a checkpoint bit for bit.

use homeseek_learn::{
    Module, Policy, PolicyConfig, PolicyInput, Tensor, Trainer, TrainerConfig, Trajectory,
};
use rand_core::{Rng, SeedableRng};

fn config() -> PolicyConfig {
    let mut c = PolicyConfig::objectnav();
    c.image_size = [8, 8];
    c.rgb = false;
    c.semantic_mask = false;
    c.cnn_channels = vec![4];
    c.cnn_groups = 2;
    c.visual_features = 8;
    c.embed = 8;
    c.goal_categories = 8;
    c.hidden = 48;
    c.layers = 2;
    c
}

/// `count` episodes of `len` steps with random labels; the previous action is
/// the previous label (teacher forcing), the goal id tells episodes apart.
fn dataset(count: usize, len: usize, seed: u64) -> Vec<Trajectory> {
    let cfg = config();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    (0..count)
        .map(|e| {
            let labels: Vec<usize> = (0..len).map(|_| (rng.next_u32() % 6) as usize).collect();
            let prev = (0..len)
                .map(|t| if t == 0 { cfg.actions } else { labels[t - 1] })
                .collect();
            let mut masks = vec![1.0; len];
            masks[0] = 0.0;
            Trajectory {
                input: PolicyInput {
                    steps: len,
                    envs: 1,
                    rgb: None,
                    depth: Some(homeseek_learn::init::uniform(
                        &mut rng,
                        vec![len, 1, 8, 8],
                        0.5,
                    )),
                    semantic_mask: None,
                    gps: Some(
                        Tensor::from_vec(
                            vec![len, 2],
                            (0..2 * len).map(|i| i as f32 * 0.1).collect(),
                        )
                        .unwrap(),
                    ),
                    compass: Some((0..len).map(|t| t as f32 * 0.2).collect()),
                    goal: Some(vec![e % 8; len]),
                    prev_action: prev,
                    instruction: None,
                    masks,
                },
                weights: vec![1.0; len],
                labels,
            }
        })
        .collect()
}

#[test]
fn a_policy_memorises_a_set_of_sequences() {
    let data = dataset(8, 12, 1);
    let mut policy =
        Policy::<f32>::new(&config(), &mut rand_pcg::Pcg64Mcg::seed_from_u64(2)).unwrap();
    let mut trainer = Trainer::new(TrainerConfig {
        chunk: 6,
        envs: 4,
        lr: 3e-3,
        max_grad_norm: 1.0,
        seed: 3,
        threads: 1,
        lr_decay: false,
    })
    .unwrap();
    let mut best = 0.0;
    for _ in 0..400 {
        let stats = trainer.train_epoch(&mut policy, &data).unwrap();
        best = stats.accuracy;
        if stats.accuracy > 0.99 {
            break;
        }
    }
    assert!(best > 0.99, "accuracy {best}");
    // Acting step by step with the carried state reproduces the labels.
    let e = &data[5];
    let mut h = policy.initial_hidden(1);
    let mut hits = 0;
    for t in 0..e.labels.len() {
        let row = |v: &Option<Tensor<f32>>, w: usize| {
            v.as_ref().map(|v| {
                Tensor::from_vec(
                    [1].iter()
                        .copied()
                        .chain(v.shape()[1..].iter().copied())
                        .collect(),
                    v.data()[t * w..][..w].to_vec(),
                )
                .unwrap()
            })
        };
        let x = PolicyInput {
            steps: 1,
            envs: 1,
            rgb: None,
            depth: row(&e.input.depth, 64),
            semantic_mask: None,
            gps: row(&e.input.gps, 2),
            compass: e.input.compass.as_ref().map(|c| vec![c[t]]),
            goal: e.input.goal.as_ref().map(|g| vec![g[t]]),
            prev_action: vec![e.input.prev_action[t]],
            instruction: None,
            masks: vec![e.input.masks[t]],
        };
        let a = policy.act::<rand_pcg::Pcg64Mcg>(&x, &mut h, None).unwrap();
        hits += usize::from(a[0] == e.labels[t]);
    }
    assert!(hits >= e.labels.len() - 1, "{hits}/{}", e.labels.len());
}

#[test]
fn training_resumes_from_a_checkpoint_bit_for_bit() {
    for threads in [1, 2] {
        resumes_bit_for_bit(threads);
    }
}

fn resumes_bit_for_bit(threads: usize) {
    let data = dataset(10, 9, 4);
    let cfg = TrainerConfig {
        chunk: 4,
        envs: 3,
        lr: 1e-3,
        max_grad_norm: 0.2,
        seed: 7,
        threads,
        lr_decay: false,
    };
    let fresh =
        || Policy::<f32>::new(&config(), &mut rand_pcg::Pcg64Mcg::seed_from_u64(5)).unwrap();
    // Three epochs straight.
    let mut a = fresh();
    let mut ta = Trainer::new(cfg.clone()).unwrap();
    for _ in 0..3 {
        ta.train_epoch(&mut a, &data).unwrap();
    }
    // One epoch, a checkpoint, a restart, two more.
    let mut b = fresh();
    let mut tb = Trainer::new(cfg).unwrap();
    tb.train_epoch(&mut b, &data).unwrap();
    let ckpt = tb.checkpoint(&b).unwrap();
    assert!(ckpt.meta.contains("\"epoch\": 1"));
    drop((b, tb));
    let (mut b, mut tb) = Trainer::resume(&ckpt).unwrap();
    assert_eq!(tb.epoch(), 1);
    for _ in 0..2 {
        tb.train_epoch(&mut b, &data).unwrap();
    }
    for (p, q) in a.params().iter().zip(b.params()) {
        assert_eq!(p.name, q.name);
        let bits = |t: &Tensor<f32>| t.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&p.value),
            bits(&q.value),
            "{} ({threads} threads)",
            p.name
        );
    }
    // A corrupted checkpoint is an error, not a panic.
    let mut bad = ckpt.clone();
    bad.tensors.truncate(100);
    assert!(Trainer::resume(&bad).is_err());
    let mut bad = ckpt.clone();
    bad.meta = "{".into();
    assert!(Trainer::resume(&bad).is_err());
    // A newer format is refused by name, not half-read.
    let mut newer = ckpt;
    newer.meta = newer.meta.replace(
        homeseek_learn::CHECKPOINT_FORMAT,
        "homeseek-learn checkpoint v2",
    );
    let Err(e) = Trainer::resume(&newer) else {
        panic!("a newer format was read");
    };
    let e = e.to_string();
    assert!(e.contains("checkpoint v2") && e.contains("newer"), "{e}");
}

#[test]
fn bad_trajectories_are_errors() {
    let mut data = dataset(2, 5, 1);
    data[1].labels.pop();
    let mut policy =
        Policy::<f32>::new(&config(), &mut rand_pcg::Pcg64Mcg::seed_from_u64(2)).unwrap();
    let mut trainer = Trainer::new(TrainerConfig::default()).unwrap();
    assert!(
        trainer
            .train_epoch(&mut policy, &data)
            .unwrap_err()
            .to_string()
            .contains("trajectory 1")
    );
    assert!(
        Trainer::new(TrainerConfig {
            chunk: 0,
            ..TrainerConfig::default()
        })
        .is_err()
    );
}

#[test]
fn an_instruction_policy_trains_one_trajectory_per_chunk() {
    let mut cfg = PolicyConfig::pickplace(10);
    cfg.image_size = [8, 8];
    cfg.rgb = false;
    cfg.cnn_channels = vec![4];
    cfg.cnn_groups = 2;
    cfg.visual_features = 8;
    cfg.embed = 8;
    cfg.instruction_hidden = 8;
    cfg.hidden = 24;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let data: Vec<Trajectory> = (0..6)
        .map(|e| {
            let len = 5 + e % 3;
            // The label depends only on the instruction: it must be read.
            let label = e % 3;
            let mut masks = vec![1.0; len];
            masks[0] = 0.0;
            Trajectory {
                input: PolicyInput {
                    steps: len,
                    envs: 1,
                    rgb: None,
                    depth: Some(homeseek_learn::init::uniform(
                        &mut rng,
                        vec![len, 1, 8, 8],
                        0.5,
                    )),
                    semantic_mask: None,
                    gps: None,
                    compass: None,
                    goal: None,
                    prev_action: vec![cfg.actions; len],
                    instruction: Some((vec![1 + label, 4, 5], vec![3])),
                    masks,
                },
                labels: vec![label; len],
                weights: vec![1.0; len],
            }
        })
        .collect();
    let mut policy = Policy::<f32>::new(&cfg, &mut rng).unwrap();
    let mut trainer = Trainer::new(TrainerConfig {
        chunk: 8,
        envs: 2,
        lr: 3e-3,
        max_grad_norm: 1.0,
        seed: 1,
        threads: 1,
        lr_decay: false,
    })
    .unwrap();
    let first = trainer.train_epoch(&mut policy, &data).unwrap();
    let mut last = first.clone();
    for _ in 0..600 {
        last = trainer.train_epoch(&mut policy, &data).unwrap();
        if last.accuracy > 0.99 {
            break;
        }
    }
    assert_eq!(
        first.chunks, 3,
        "6 trajectories, 2 streams, one trajectory per chunk"
    );
    assert!(
        last.loss < first.loss * 0.5 && last.accuracy > 0.99,
        "{first:?} -> {last:?}"
    );
}

#[test]
fn two_threads_are_deterministic_and_agree_with_one() {
    let data = dataset(12, 9, 8);
    let run = |threads: usize| {
        let mut p =
            Policy::<f32>::new(&config(), &mut rand_pcg::Pcg64Mcg::seed_from_u64(5)).unwrap();
        let mut t = Trainer::new(TrainerConfig {
            chunk: 4,
            envs: 4,
            lr: 1e-3,
            max_grad_norm: 0.2,
            seed: 3,
            threads,
            lr_decay: false,
        })
        .unwrap();
        let losses: Vec<f64> = (0..3)
            .map(|_| t.train_epoch(&mut p, &data).unwrap().loss)
            .collect();
        let bits: Vec<u32> = p
            .params()
            .iter()
            .flat_map(|q| {
                q.value
                    .data()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect();
        (losses, bits)
    };
    let (l1, _) = run(1);
    let (l2, b2) = run(2);
    let (l2_again, b2_again) = run(2);
    assert_eq!(b2, b2_again, "two threads, run twice");
    assert_eq!(l2, l2_again);
    for (a, b) in l1.iter().zip(&l2) {
        assert!((a - b).abs() <= 1e-4 * a.abs().max(1.0), "{a} vs {b}");
    }
}

#[test]
fn threaded_products_and_convolutions_match_sequential() {
    use homeseek_learn::layers::Conv2d;
    use homeseek_learn::{Real, with_threads};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let a = homeseek_learn::init::uniform(&mut rng, vec![96, 160], 1.0);
    let b = homeseek_learn::init::uniform(&mut rng, vec![160, 200], 1.0);
    let product = || {
        let mut c = vec![0.0f32; 96 * 200];
        f32::gemm(
            &mut c,
            a.data(),
            b.data(),
            96,
            160,
            200,
            false,
            false,
            false,
        );
        c
    };
    let seq = product();
    let par = with_threads(2, product);
    for (x, y) in seq.iter().zip(&par) {
        assert!((x - y).abs() <= 1e-4 * x.abs().max(1.0), "{x} vs {y}");
    }
    // im2col (3 input channels) and taps (12).
    for c in [3, 12] {
        let conv = Conv2d::<f32>::new("c", c, 8, 3, 2, 1, &mut rng).unwrap();
        let x = homeseek_learn::init::uniform(&mut rng, vec![7, c, 17, 15], 1.0);
        let y1 = conv.forward(&x).unwrap();
        let y2 = with_threads(2, || conv.forward(&x).unwrap());
        // Each output element is computed the same way: bit-identical.
        assert_eq!(y1.data(), y2.data());
        let dy = homeseek_learn::init::uniform(&mut rng, y1.shape().to_vec(), 1.0);
        let (mut c1, mut c2) = (conv.clone(), conv.clone());
        let dx1 = c1.backward(&x, &dy).unwrap();
        let dx2 = with_threads(2, || c2.backward(&x, &dy).unwrap());
        assert_eq!(dx1.data(), dx2.data(), "input gradients are per sample");
        for (g1, g2) in c1.weight.grad.data().iter().zip(c2.weight.grad.data()) {
            assert!((g1 - g2).abs() <= 1e-4 * g1.abs().max(1.0), "{g1} vs {g2}");
        }
    }
}

#[test]
fn the_learning_rate_decays_linearly_over_the_planned_steps() {
    let data = dataset(10, 9, 6);
    let policy_cfg = config();
    let cfg = TrainerConfig {
        chunk: 4,
        envs: 3,
        lr: 1e-3,
        lr_decay: true,
        ..TrainerConfig::default()
    };
    let fresh =
        || Policy::<f32>::new(&policy_cfg, &mut rand_pcg::Pcg64Mcg::seed_from_u64(8)).unwrap();
    // Without a plan the trainer refuses rather than train at a constant rate.
    let mut unplanned = Trainer::new(cfg.clone()).unwrap();
    let e = unplanned.train_epoch(&mut fresh(), &data).unwrap_err();
    assert!(e.to_string().contains("Trainer::plan"), "{e}");

    // The plan counts exactly the optimiser steps training takes.
    let mut trainer = Trainer::new(cfg.clone()).unwrap();
    let planned = trainer.plan(&policy_cfg, &data, 4);
    let mut policy = fresh();
    let taken: usize = (0..4)
        .map(|_| trainer.train_epoch(&mut policy, &data).unwrap().chunks)
        .sum();
    assert_eq!(planned, taken as u64);
    assert!(planned > 4);

    // Decayed training differs from constant-rate training from the second
    // step on, and a decayed run resumed from a checkpoint goes on bit for bit.
    let mut constant = Trainer::new(TrainerConfig {
        lr_decay: false,
        ..cfg.clone()
    })
    .unwrap();
    let mut p_const = fresh();
    for _ in 0..4 {
        constant.train_epoch(&mut p_const, &data).unwrap();
    }
    assert_ne!(
        p_const.params()[0].value.data(),
        policy.params()[0].value.data()
    );
    let mut first = Trainer::new(cfg).unwrap();
    first.plan(&policy_cfg, &data, 4);
    let mut p = fresh();
    for _ in 0..2 {
        first.train_epoch(&mut p, &data).unwrap();
    }
    let (mut p_resumed, mut resumed) = Trainer::resume(&first.checkpoint(&p).unwrap()).unwrap();
    for _ in 0..2 {
        resumed.train_epoch(&mut p_resumed, &data).unwrap();
    }
    for (a, b) in p_resumed.params().iter().zip(policy.params()) {
        assert_eq!(a.value.data(), b.value.data(), "{}", a.name);
    }
}
