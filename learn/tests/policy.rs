//! The whole policy: gradients against finite differences in f64 (a GRU
//! through 16 steps with an episode start in the middle), configs, acting.

use homeseek_learn::loss::weighted_cross_entropy;
use homeseek_learn::{Module, Policy, PolicyConfig, PolicyInput, Tensor};
use rand_core::SeedableRng;

const H: f64 = 1e-6;

fn tiny(objectnav: bool) -> PolicyConfig {
    let mut c = if objectnav {
        PolicyConfig::objectnav()
    } else {
        PolicyConfig::pickplace(7)
    };
    c.image_size = [8, 8];
    c.cnn_channels = vec![2, 2];
    c.cnn_groups = 2;
    c.visual_features = 3;
    c.embed = 2;
    c.goal_categories = if objectnav { 4 } else { 0 };
    c.instruction_hidden = if objectnav { 0 } else { 3 };
    c.hidden = 4;
    c.layers = 2;
    c
}

fn input(cfg: &PolicyConfig, steps: usize, envs: usize, seed: u64) -> PolicyInput<f64> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let rows = steps * envs;
    let [h, w] = cfg.image_size;
    let img = |ch: usize, rng: &mut rand_pcg::Pcg64Mcg| {
        homeseek_learn::init::uniform(rng, vec![rows, ch, h, w], 1.0)
    };
    let mut masks = vec![1.0; rows];
    masks[(steps / 2) * envs] = 0.0; // an episode starts mid-chunk in sequence 0
    PolicyInput {
        steps,
        envs,
        rgb: cfg.rgb.then(|| img(3, &mut rng)),
        depth: cfg.depth.then(|| img(1, &mut rng)),
        semantic_mask: cfg.semantic_mask.then(|| img(1, &mut rng)),
        gps: cfg
            .gps
            .then(|| homeseek_learn::init::uniform(&mut rng, vec![rows, 2], 2.0)),
        compass: cfg
            .compass
            .then(|| (0..rows).map(|i| (i as f64 * 0.37).sin() * 3.0).collect()),
        goal: (cfg.goal_categories > 0)
            .then(|| (0..rows).map(|i| (i / 3) % cfg.goal_categories).collect()),
        prev_action: (0..rows)
            .map(|i| {
                if i < envs {
                    cfg.actions
                } else {
                    (i * 5) % cfg.actions
                }
            })
            .collect(),
        instruction: (cfg.instruction_vocab > 0).then(|| {
            let l = 4;
            let tokens = (0..envs * l)
                .map(|i| (i * 3 + 1) % cfg.instruction_vocab)
                .collect();
            (tokens, (0..envs).map(|n| l - n % 2).collect())
        }),
        masks,
    }
}

fn loss(
    p: &Policy<f64>,
    x: &PolicyInput<f64>,
    labels: &[usize],
    weights: &[f64],
) -> (f64, Tensor<f64>) {
    let h0 = homeseek_learn::init::uniform(
        &mut rand_pcg::Pcg64Mcg::seed_from_u64(9),
        vec![p.config().layers, x.envs, p.config().hidden],
        0.5,
    );
    let (logits, _, _) = p.forward(x, &h0).unwrap();
    weighted_cross_entropy(&logits, labels, weights).unwrap()
}

fn gradcheck(objectnav: bool) {
    let cfg = tiny(objectnav);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let mut policy = Policy::<f64>::new(&cfg, &mut rng).unwrap();
    let (steps, envs) = (16, 2);
    let x = input(&cfg, steps, envs, 5);
    let labels: Vec<usize> = (0..steps * envs)
        .map(|i| (i * 7 + 1) % cfg.actions)
        .collect();
    let weights: Vec<f64> = (0..steps * envs).map(|i| 1.0 + (i % 3) as f64).collect();
    let h0 = homeseek_learn::init::uniform(
        &mut rand_pcg::Pcg64Mcg::seed_from_u64(9),
        vec![cfg.layers, envs, cfg.hidden],
        0.5,
    );
    let (logits, _, cache) = policy.forward(&x, &h0).unwrap();
    let (_, dlogits) = weighted_cross_entropy(&logits, &labels, &weights).unwrap();
    policy.zero_grad();
    policy.backward(&x, &cache, &dlogits).unwrap();
    let mut checked = 0;
    for pi in 0..policy.params().len() {
        let analytic = policy.params()[pi].grad.clone();
        let stride = (analytic.len() / 12).max(1);
        for k in (0..analytic.len()).step_by(stride) {
            let mut p = policy.clone();
            p.params_mut()[pi].value.data_mut()[k] += H;
            let fp = loss(&p, &x, &labels, &weights).0;
            p.params_mut()[pi].value.data_mut()[k] -= 2.0 * H;
            let fm = loss(&p, &x, &labels, &weights).0;
            let num = (fp - fm) / (2.0 * H);
            let a = analytic.data()[k];
            assert!(
                (num - a).abs() <= 1e-5 * num.abs().max(a.abs()).max(1e-3),
                "{}[{k}]: numeric {num} vs analytic {a}",
                policy.params()[pi].name
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn objectnav_policy_gradients_match_finite_differences() {
    gradcheck(true);
}

#[test]
fn pickplace_policy_gradients_match_finite_differences() {
    gradcheck(false);
}

#[test]
fn configs_serialise_and_bad_inputs_are_errors() {
    let cfg = PolicyConfig::objectnav();
    let json = serde_json::to_string(&cfg).unwrap();
    let back: PolicyConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, cfg);
    let mut bad = tiny(true);
    bad.cnn_groups = 3;
    assert!(Policy::<f32>::new(&bad, &mut rand_pcg::Pcg64Mcg::seed_from_u64(1)).is_err());
    let cfg = tiny(true);
    let p = Policy::<f64>::new(&cfg, &mut rand_pcg::Pcg64Mcg::seed_from_u64(1)).unwrap();
    let mut x = input(&cfg, 2, 1, 1);
    x.goal = Some(vec![99, 0]);
    assert!(
        p.forward(&x, &p.initial_hidden(1))
            .unwrap_err()
            .to_string()
            .contains("goal id 99")
    );
    let mut x = input(&cfg, 2, 1, 1);
    x.rgb = None;
    assert!(p.forward(&x, &p.initial_hidden(1)).is_err());
}

#[test]
fn act_is_greedy_or_sampled_and_carries_the_state() {
    let cfg = tiny(true);
    let p = Policy::<f64>::new(&cfg, &mut rand_pcg::Pcg64Mcg::seed_from_u64(1)).unwrap();
    let x = input(&cfg, 1, 3, 2);
    let mut h = p.initial_hidden(3);
    let a = p.act::<rand_pcg::Pcg64Mcg>(&x, &mut h, None).unwrap();
    assert_eq!(a.len(), 3);
    assert!(a.iter().all(|&a| a < cfg.actions));
    assert!(h.data().iter().any(|&v| v != 0.0), "the state moved");
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let mut h2 = p.initial_hidden(3);
    let s = p.act(&x, &mut h2, Some(&mut rng)).unwrap();
    assert!(s.iter().all(|&a| a < cfg.actions));
    assert!(
        p.act::<rand_pcg::Pcg64Mcg>(&input(&cfg, 2, 3, 2), &mut h, None)
            .is_err()
    );
}
