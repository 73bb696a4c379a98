//! The GRU: gradients through time against finite differences in f64, the
//! initialisation, and a memory task it must learn.

use homeseek_learn::init::orthogonal;
use homeseek_learn::layers::{Gru, Linear};
use homeseek_learn::loss::weighted_cross_entropy;
use homeseek_learn::optim::{Adam, clip_grad_norm};
use homeseek_learn::{Module, Param, Tensor};
use rand_core::SeedableRng;

const H: f64 = 1e-6;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 2e-6 * a.abs().max(b.abs()).max(1e-3)
}

/// A GRU with non-zero biases (so their gradients are exercised in general
/// position), an input `[steps, n, inputs]` and an initial state.
fn random_gru(
    rng: &mut rand_pcg::Pcg64Mcg,
    steps: usize,
    n: usize,
    inputs: usize,
    hidden: usize,
    layers: usize,
) -> (Gru<f64>, Tensor<f64>, Tensor<f64>) {
    let mut gru = Gru::<f64>::new("rnn", inputs, hidden, layers, rng);
    for p in gru.params_mut() {
        if p.name.contains("bias") {
            p.value = homeseek_learn::init::uniform(rng, p.value.shape().to_vec(), 0.5);
        }
    }
    let x = homeseek_learn::init::uniform::<f64, _>(rng, vec![steps, n, inputs], 1.0);
    let h0 = homeseek_learn::init::uniform::<f64, _>(rng, vec![layers, n, hidden], 1.0);
    (gru, x, h0)
}

#[test]
fn gradients_through_16_steps_with_a_mask_in_the_middle() {
    let (steps, n, inputs, hidden, layers) = (16, 2, 3, 4, 2);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    let (mut gru, x, h0) = random_gru(&mut rng, steps, n, inputs, hidden, layers);
    let mut masks = vec![1.0f64; steps * n];
    masks[8 * n] = 0.0; // column 0 starts a new episode at step 8
    let r = homeseek_learn::init::uniform::<f64, _>(&mut rng, vec![steps, n, hidden], 1.0);
    let rh = homeseek_learn::init::uniform::<f64, _>(&mut rng, vec![layers, n, hidden], 1.0);
    let f = |g: &Gru<f64>, x: &Tensor<f64>, h0: &Tensor<f64>| {
        let o = g.forward(x, h0, &masks).unwrap();
        o.output
            .data()
            .iter()
            .zip(r.data())
            .map(|(a, b)| a * b)
            .sum::<f64>()
            + o.hidden
                .data()
                .iter()
                .zip(rh.data())
                .map(|(a, b)| a * b)
                .sum::<f64>()
    };
    let out = gru.forward(&x, &h0, &masks).unwrap();
    let (dx, dh0) = gru.backward(&out, &masks, &r, &rh).unwrap();
    for k in 0..x.len() {
        let (mut p, mut m) = (x.clone(), x.clone());
        p.data_mut()[k] += H;
        m.data_mut()[k] -= H;
        let num = (f(&gru, &p, &h0) - f(&gru, &m, &h0)) / (2.0 * H);
        assert!(
            close(num, dx.data()[k]),
            "dx[{k}] {num} vs {}",
            dx.data()[k]
        );
    }
    for k in 0..h0.len() {
        let (mut p, mut m) = (h0.clone(), h0.clone());
        p.data_mut()[k] += H;
        m.data_mut()[k] -= H;
        let num = (f(&gru, &x, &p) - f(&gru, &x, &m)) / (2.0 * H);
        assert!(
            close(num, dh0.data()[k]),
            "dh0[{k}] {num} vs {}",
            dh0.data()[k]
        );
    }
    // The mask cuts column 0 off at step 8: with the loss on later steps
    // only, its initial state gets no gradient at all, column 1's does.
    {
        let mut late = r.clone();
        late.data_mut()[..8 * n * hidden].fill(0.0);
        let mut g = gru.clone();
        g.zero_grad();
        let (_, dh0) = g.backward(&out, &masks, &late, &rh).unwrap();
        for l in 0..layers {
            for j in 0..hidden {
                assert_eq!(
                    dh0.data()[(l * n) * hidden + j],
                    0.0,
                    "column 0 leaks across the episode start"
                );
            }
        }
        assert!(dh0.data()[hidden..2 * hidden].iter().any(|&v| v != 0.0));
    }
    let grads: Vec<Tensor<f64>> = gru.params().iter().map(|p| p.grad.clone()).collect();
    for (pi, g) in grads.iter().enumerate() {
        for k in 0..g.len() {
            let mut a = gru.clone();
            a.params_mut()[pi].value.data_mut()[k] += H;
            let fp = f(&a, &x, &h0);
            a.params_mut()[pi].value.data_mut()[k] -= 2.0 * H;
            let fm = f(&a, &x, &h0);
            let num = (fp - fm) / (2.0 * H);
            assert!(
                close(num, g.data()[k]),
                "{}[{k}] {num} vs {}",
                gru.params()[pi].name,
                g.data()[k]
            );
        }
    }
}

/// With two threads each takes half the hidden units of every step (at
/// least 64 each): the outputs and every gradient must match one thread's.
#[test]
fn two_threads_split_the_units_and_agree_with_one() {
    let (steps, n, inputs, hidden, layers) = (6, 3, 5, 130, 2);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let (gru, x, h0) = random_gru(&mut rng, steps, n, inputs, hidden, layers);
    let mut masks = vec![1.0f64; steps * n];
    masks[3 * n + 1] = 0.0;
    let dout = homeseek_learn::init::uniform::<f64, _>(&mut rng, vec![steps, n, hidden], 1.0);
    let dh = homeseek_learn::init::uniform::<f64, _>(&mut rng, vec![layers, n, hidden], 1.0);
    let run = |threads: usize| {
        let mut g = gru.clone();
        homeseek_learn::with_threads(threads, || {
            let o = g.forward(&x, &h0, &masks).unwrap();
            let (dx, dh0) = g.backward(&o, &masks, &dout, &dh).unwrap();
            let grads: Vec<Vec<f64>> = g.params().iter().map(|p| p.grad.data().to_vec()).collect();
            (
                o.output.data().to_vec(),
                o.hidden.data().to_vec(),
                dx.data().to_vec(),
                dh0.data().to_vec(),
                grads,
            )
        })
    };
    let (one, two) = (run(1), run(2));
    let same = |a: &[f64], b: &[f64], what: &str| {
        assert_eq!(a.len(), b.len());
        for (k, (u, v)) in a.iter().zip(b).enumerate() {
            assert!(
                (u - v).abs() <= 1e-12 * u.abs().max(1.0),
                "{what}[{k}]: {u} vs {v}"
            );
        }
    };
    same(&one.0, &two.0, "output");
    same(&one.1, &two.1, "hidden");
    same(&one.2, &two.2, "dx");
    same(&one.3, &two.3, "dh0");
    for (k, (a, b)) in one.4.iter().zip(&two.4).enumerate() {
        same(a, b, gru.params()[k].name.as_str());
    }
    // Not trivially equal: the gradients are far from zero.
    assert!(one.2.iter().any(|v| v.abs() > 1e-3));
}

#[test]
fn orthogonal_initialisation_and_pytorch_names() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
    for (rows, cols) in [(12usize, 4usize), (4, 12), (6, 6)] {
        let w = orthogonal::<f64, _>(&mut rng, rows, cols, 1.0);
        let (a, b) = if rows >= cols {
            (cols, rows)
        } else {
            (rows, cols)
        };
        // The `a` short vectors are orthonormal.
        for i in 0..a {
            for j in 0..a {
                let dot: f64 = (0..b)
                    .map(|t| {
                        if rows >= cols {
                            w.data()[t * cols + i] * w.data()[t * cols + j]
                        } else {
                            w.data()[i * cols + t] * w.data()[j * cols + t]
                        }
                    })
                    .sum();
                assert!((dot - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9);
            }
        }
    }
    let gru = Gru::<f32>::new("rnn", 3, 4, 2, &mut rng);
    let names: Vec<&str> = gru.params().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "rnn.weight_ih_l0",
            "rnn.weight_hh_l0",
            "rnn.bias_ih_l0",
            "rnn.bias_hh_l0",
            "rnn.weight_ih_l1",
            "rnn.weight_hh_l1",
            "rnn.bias_ih_l1",
            "rnn.bias_hh_l1"
        ]
    );
    assert_eq!(gru.params()[0].value.shape(), &[12, 3]);
    assert!(gru.params()[2].value.data().iter().all(|&b| b == 0.0));
}

/// The output at step t must be the input bit from step t − 3: only memory
/// can do that. Trained with truncated BPTT (chunks of 16 steps, the hidden
/// state carried on detached) and gradient clipping.
#[test]
fn the_gru_learns_a_delay_task() {
    let (n, chunk, chunks, delay, hidden) = (16, 16, 3, 3, 24);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let mut gru = Gru::<f32>::new("rnn", 2, hidden, 1, &mut rng);
    let mut head = Linear::<f32>::new("head", hidden, 2, &mut rng);
    let mut adam = Adam::new(0.01);
    let steps = chunk * chunks;
    let mut accuracy = 0.0;
    for epoch in 0..300 {
        let bits: Vec<usize> = (0..steps * n)
            .map(|_| (homeseek_learn::init::unit(&mut rng) * 2.0) as usize)
            .collect();
        let mut h = Tensor::zeros(vec![1, n, hidden]);
        let (mut right, mut total) = (0, 0);
        for c in 0..chunks {
            let mut x = Tensor::zeros(vec![chunk, n, 2]);
            let (mut labels, mut weights, masks) = (
                vec![0usize; chunk * n],
                vec![0.0f32; chunk * n],
                vec![1.0f32; chunk * n],
            );
            for t in 0..chunk {
                for b in 0..n {
                    let gt = c * chunk + t;
                    x.data_mut()[(t * n + b) * 2 + bits[gt * n + b]] = 1.0;
                    if gt >= delay {
                        labels[t * n + b] = bits[(gt - delay) * n + b];
                        weights[t * n + b] = 1.0;
                    }
                }
            }
            gru.zero_grad();
            head.zero_grad();
            let out = gru.forward(&x, &h, &masks).unwrap();
            let flat =
                Tensor::from_vec(vec![chunk * n, hidden], out.output.data().to_vec()).unwrap();
            let z = head.forward(&flat).unwrap();
            let logits = Tensor::from_vec(vec![chunk, n, 2], z.data().to_vec()).unwrap();
            let (_, g) = weighted_cross_entropy(&logits, &labels, &weights).unwrap();
            for i in 0..chunk * n {
                if weights[i] > 0.0 {
                    total += 1;
                    right +=
                        ((z.data()[2 * i + 1] > z.data()[2 * i]) as usize == labels[i]) as usize;
                }
            }
            let dflat = head
                .backward(
                    &flat,
                    &Tensor::from_vec(vec![chunk * n, 2], g.data().to_vec()).unwrap(),
                )
                .unwrap();
            let dout = Tensor::from_vec(vec![chunk, n, hidden], dflat.data().to_vec()).unwrap();
            gru.backward(&out, &masks, &dout, &Tensor::zeros(vec![1, n, hidden]))
                .unwrap();
            let mut params: Vec<&mut Param<f32>> = gru
                .params_mut()
                .into_iter()
                .chain(head.params_mut())
                .collect();
            clip_grad_norm(&mut params, 1.0);
            adam.step(&mut params).unwrap();
            h = out.hidden; // carried on, detached
        }
        accuracy = right as f64 / total as f64;
        if epoch > 20 && accuracy > 0.995 {
            break;
        }
    }
    assert!(accuracy > 0.99, "delay-task accuracy {accuracy}");
}

/// The instruction LSTM: final-state gradients through padded sequences of
/// different lengths, against finite differences in f64.
#[test]
fn lstm_gradients_over_padded_sequences() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(21);
    let mut lstm = homeseek_learn::layers::Lstm::<f64>::new("instruction", 3, 4, &mut rng);
    let lengths = [5, 3, 1];
    let x = homeseek_learn::init::uniform::<f64, _>(&mut rng, vec![5, 3, 3], 1.0);
    let r = homeseek_learn::init::uniform::<f64, _>(&mut rng, vec![3, 4], 1.0);
    let f = |l: &homeseek_learn::layers::Lstm<f64>, x: &Tensor<f64>| {
        l.forward(x, &lengths)
            .unwrap()
            .hidden
            .data()
            .iter()
            .zip(r.data())
            .map(|(a, b)| a * b)
            .sum::<f64>()
    };
    let out = lstm.forward(&x, &lengths).unwrap();
    let dx = lstm.backward(&out, &r).unwrap();
    for k in 0..x.len() {
        let (mut p, mut m) = (x.clone(), x.clone());
        p.data_mut()[k] += H;
        m.data_mut()[k] -= H;
        let num = (f(&lstm, &p) - f(&lstm, &m)) / (2.0 * H);
        assert!(
            close(num, dx.data()[k]),
            "dx[{k}] {num} vs {}",
            dx.data()[k]
        );
    }
    // Padding steps get no gradient and change nothing.
    assert!(
        dx.data()[(4 * 3 + 1) * 3..(4 * 3 + 2) * 3]
            .iter()
            .all(|&v| v == 0.0)
    );
    let grads: Vec<Tensor<f64>> = lstm.params().iter().map(|p| p.grad.clone()).collect();
    for (pi, g) in grads.iter().enumerate() {
        for k in 0..g.len() {
            let mut a = lstm.clone();
            a.params_mut()[pi].value.data_mut()[k] += H;
            let fp = f(&a, &x);
            a.params_mut()[pi].value.data_mut()[k] -= 2.0 * H;
            let fm = f(&a, &x);
            assert!(
                close((fp - fm) / (2.0 * H), g.data()[k]),
                "{}[{k}]",
                lstm.params()[pi].name
            );
        }
    }
}

/// A rollout's single steps (which multiply by `weight_hh` as it is) give
/// the outputs of one long forward pass (which transposes it first), on one
/// thread and on two.
#[test]
fn single_steps_agree_with_a_whole_sequence() {
    let (steps, n, inputs, hidden, layers) = (12, 3, 5, 130, 2);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
    let (gru, x, h0) = random_gru(&mut rng, steps, n, inputs, hidden, layers);
    let masks = vec![1.0f64; steps * n];
    for threads in [1, 2] {
        homeseek_learn::with_threads(threads, || {
            let whole = gru.forward(&x, &h0, &masks).unwrap();
            let mut h = h0.clone();
            for t in 0..steps {
                let xt = Tensor::from_vec(
                    vec![1, n, inputs],
                    x.data()[t * n * inputs..(t + 1) * n * inputs].to_vec(),
                )
                .unwrap();
                let o = gru.forward(&xt, &h, &masks[..n]).unwrap();
                let want = &whole.output.data()[t * n * hidden..(t + 1) * n * hidden];
                for (a, b) in o.output.data().iter().zip(want) {
                    assert!(
                        (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                        "step {t}: {a} vs {b}"
                    );
                }
                h = o.hidden;
            }
        });
    }
}
