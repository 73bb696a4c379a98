//! Gradient checks: every layer's backward pass against central finite
//! differences in f64, over random shapes.

use homeseek_learn::layers::{Conv2d, ConvAlgorithm, Linear, Relu};
use homeseek_learn::loss::weighted_cross_entropy;
use homeseek_learn::{Module, Tensor};
use proptest::prelude::*;
use rand_core::SeedableRng;

const H: f64 = 1e-6;

fn random(shape: Vec<usize>, seed: u64) -> Tensor<f64> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    homeseek_learn::init::uniform(&mut rng, shape, 1.0)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-3)
}

/// `f = Σ r ⊙ y`: its gradient with respect to `y` is `r`.
fn project(y: &Tensor<f64>, r: &Tensor<f64>) -> f64 {
    y.data().iter().zip(r.data()).map(|(a, b)| a * b).sum()
}

/// Every parameter's gradient against central differences of `f`.
fn check_param_grads<M: Module<f64> + Clone>(layer: &M, f: impl Fn(&M) -> f64) {
    for pi in 0..layer.params().len() {
        let analytic = layer.params()[pi].grad.clone();
        for k in 0..analytic.len() {
            let mut l = layer.clone();
            l.params_mut()[pi].value.data_mut()[k] += H;
            let fp = f(&l);
            l.params_mut()[pi].value.data_mut()[k] -= 2.0 * H;
            let fm = f(&l);
            let num = (fp - fm) / (2.0 * H);
            assert!(
                close(num, analytic.data()[k]),
                "{}[{k}] {num} vs {}",
                layer.params()[pi].name,
                analytic.data()[k]
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn linear_gradients(n in 1usize..5, i in 1usize..7, o in 1usize..6, seed in any::<u64>()) {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut layer = Linear::<f64>::new("fc", i, o, &mut rng);
        let x = random(vec![n, i], seed ^ 1);
        let r = random(vec![n, o], seed ^ 2);
        let dx = layer.backward(&x, &r).unwrap();
        // Input gradient.
        for k in 0..x.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp.data_mut()[k] += H;
            xm.data_mut()[k] -= H;
            let num = (project(&layer.forward(&xp).unwrap(), &r) - project(&layer.forward(&xm).unwrap(), &r)) / (2.0 * H);
            prop_assert!(close(num, dx.data()[k]), "dx[{k}] {num} vs {}", dx.data()[k]);
        }
        check_param_grads(&layer, |l| project(&l.forward(&x).unwrap(), &r));
    }

    #[test]
    // Widths up to 40 reach the eight-at-a-time gather and scatter of
    // stride 2 (and their 15-input last block).
    // Both algorithms: taps also over strides of 3 and paddings of 2.
    fn conv2d_gradients(n in 1usize..3, c in 1usize..3, o in 1usize..3, hw in 3usize..7, w in 3usize..40, k in 1usize..4, stride in 1usize..4, pad in 0usize..3, taps in any::<bool>(), seed in any::<u64>()) {
        prop_assume!(hw + 2 * pad >= k && w + 2 * pad >= k);
        prop_assume!(taps || (stride < 3 && pad < 2));
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let algorithm = if taps { ConvAlgorithm::Taps } else { ConvAlgorithm::Im2col };
        let mut layer = Conv2d::<f64>::new("conv", c, o, k, stride, pad, &mut rng).unwrap().with_algorithm(algorithm);
        let x = random(vec![n, c, hw, w], seed ^ 1);
        let y = layer.forward(&x).unwrap();
        let r = random(y.shape().to_vec(), seed ^ 2);
        let dx = layer.backward(&x, &r).unwrap();
        for kk in 0..x.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp.data_mut()[kk] += H;
            xm.data_mut()[kk] -= H;
            let num = (project(&layer.forward(&xp).unwrap(), &r) - project(&layer.forward(&xm).unwrap(), &r)) / (2.0 * H);
            // Wide inputs sum many terms into `f`: its rounding divided by
            // `2H` is about 1e-9, hence the absolute floor.
            prop_assert!(close(num, dx.data()[kk]) || (num - dx.data()[kk]).abs() <= 1e-8, "dx[{kk}] {num} vs {}", dx.data()[kk]);
        }
        check_param_grads(&layer, |l| project(&l.forward(&x).unwrap(), &r));
    }

    #[test]
    fn conv2d_forward_equals_direct_convolution(n in 1usize..3, c in 1usize..10, o in 1usize..3, h in 1usize..9, w in 1usize..48, k in 1usize..4, stride in 1usize..4, pad in 0usize..3, algorithm in prop_oneof![Just(ConvAlgorithm::Auto), Just(ConvAlgorithm::Im2col), Just(ConvAlgorithm::Taps)], seed in any::<u64>()) {
        prop_assume!(h + 2 * pad >= k && w + 2 * pad >= k);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let layer = Conv2d::<f64>::new("conv", c, o, k, stride, pad, &mut rng).unwrap().with_algorithm(algorithm);
        let x = random(vec![n, c, h, w], seed ^ 1);
        let y = layer.forward(&x).unwrap();
        let (oh, ow) = ((h + 2 * pad - k) / stride + 1, (w + 2 * pad - k) / stride + 1);
        prop_assert_eq!(y.shape(), &[n, o, oh, ow][..]);
        let wt = layer.weight.value.data();
        for b in 0..n { for oc in 0..o { for oy in 0..oh { for ox in 0..ow {
            let mut want = layer.bias.value.data()[oc];
            for ci in 0..c { for ky in 0..k { for kx in 0..k {
                let (iy, ix) = ((oy * stride + ky) as isize - pad as isize, (ox * stride + kx) as isize - pad as isize);
                if iy >= 0 && ix >= 0 && (iy as usize) < h && (ix as usize) < w {
                    want += wt[((oc * c + ci) * k + ky) * k + kx] * x.data()[((b * c + ci) * h + iy as usize) * w + ix as usize];
                }
            }}}
            let got = y.data()[((b * o + oc) * oh + oy) * ow + ox];
            prop_assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "{got} vs {want}");
        }}}}
    }

    #[test]
    // The fused rectifier gives exactly the two layers' values in turn.
    fn conv2d_fused_rectifiers_equal_the_separate_ones(n in 1usize..3, c in 1usize..10, o in 1usize..4, h in 3usize..9, w in 3usize..40, k in 1usize..4, stride in 1usize..3, pad in 0usize..2, taps in any::<bool>(), seed in any::<u64>()) {
        prop_assume!(h + 2 * pad >= k && w + 2 * pad >= k);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let algorithm = if taps { ConvAlgorithm::Taps } else { ConvAlgorithm::Im2col };
        let layer = Conv2d::<f64>::new("conv", c, o, k, stride, pad, &mut rng).unwrap().with_algorithm(algorithm);
        // The input as a rectifier's output: some zeros.
        let x = Relu.forward(&random(vec![n, c, h, w], seed ^ 1));
        let mut y = layer.forward(&x).unwrap();
        Relu.forward_in_place(&mut y);
        let fused = layer.forward_relu(&x).unwrap();
        prop_assert_eq!(fused.data(), y.data());
        let dy = random(y.shape().to_vec(), seed ^ 2);
        let (mut a, mut b) = (layer.clone(), layer.clone());
        let mut want = a.backward(&x, &dy).unwrap();
        Relu.backward_in_place(&x, &mut want).unwrap();
        let got = b.backward_through_relu(&x, &dy).unwrap();
        prop_assert_eq!(got.data(), want.data());
        prop_assert_eq!(a.weight.grad.data(), b.weight.grad.data());
        prop_assert_eq!(a.bias.grad.data(), b.bias.grad.data());
    }

    #[test]
    fn relu_gradients(len in 1usize..30, seed in any::<u64>()) {
        let x = random(vec![len], seed);
        prop_assume!(x.data().iter().all(|v| v.abs() > 1e-3)); // away from the kink
        let r = random(vec![len], seed ^ 1);
        let dx = Relu.backward(&x, &r).unwrap();
        for k in 0..len {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp.data_mut()[k] += H;
            xm.data_mut()[k] -= H;
            let num = (project(&Relu.forward(&xp), &r) - project(&Relu.forward(&xm), &r)) / (2.0 * H);
            prop_assert!(close(num, dx.data()[k]));
        }
    }

    #[test]
    fn weighted_cross_entropy_gradients(t in 1usize..5, n in 1usize..4, a in 2usize..6, seed in any::<u64>()) {
        let logits = random(vec![t, n, a], seed);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 7);
        let labels: Vec<usize> = (0..t * n).map(|_| (homeseek_learn::init::unit(&mut rng) * a as f64) as usize % a).collect();
        let weights: Vec<f64> = (0..t * n).map(|i| if i % 3 == 0 { 3.5 } else { 1.0 }).collect();
        let (_, g) = weighted_cross_entropy(&logits, &labels, &weights).unwrap();
        for k in 0..logits.len() {
            let (mut p, mut m) = (logits.clone(), logits.clone());
            p.data_mut()[k] += H;
            m.data_mut()[k] -= H;
            let num = (weighted_cross_entropy(&p, &labels, &weights).unwrap().0 - weighted_cross_entropy(&m, &labels, &weights).unwrap().0) / (2.0 * H);
            prop_assert!(close(num, g.data()[k]), "{num} vs {}", g.data()[k]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    // Spatial sizes up to 36 reach the eight-lane sums and their remainder.
    fn group_norm_gradients(n in 1usize..3, groups in 1usize..3, per in 1usize..3, hw in 2usize..7, seed in any::<u64>()) {
        let c = groups * per;
        let mut layer = homeseek_learn::layers::GroupNorm::<f64>::new("gn", groups, c).unwrap();
        layer.weight.value = random(vec![c], seed ^ 3);
        layer.bias.value = random(vec![c], seed ^ 4);
        let x = random(vec![n, c, hw, hw], seed);
        let r = random(vec![n, c, hw, hw], seed ^ 1);
        let dx = layer.backward(&x, &r).unwrap();
        for k in 0..x.len() {
            let (mut p, mut m) = (x.clone(), x.clone());
            p.data_mut()[k] += H;
            m.data_mut()[k] -= H;
            let num = (project(&layer.forward(&p).unwrap(), &r) - project(&layer.forward(&m).unwrap(), &r)) / (2.0 * H);
            prop_assert!((num - dx.data()[k]).abs() <= 1e-5 * num.abs().max(1e-2), "dx[{k}] {num} vs {}", dx.data()[k]);
        }
        check_param_grads(&layer, |l| project(&l.forward(&x).unwrap(), &r));
    }

    #[test]
    fn group_norm_forward_is_the_definition(n in 1usize..4, groups in 1usize..4, per in 1usize..4, hw in 1usize..7, seed in any::<u64>()) {
        let c = groups * per;
        let mut layer = homeseek_learn::layers::GroupNorm::<f64>::new("gn", groups, c).unwrap();
        layer.weight.value = random(vec![c], seed ^ 3);
        layer.bias.value = random(vec![c], seed ^ 4);
        let x = random(vec![n, c, hw, hw], seed);
        let y = layer.forward(&x).unwrap();
        let m = per * hw * hw;
        for b in 0..n {
            for g in 0..groups {
                let v = &x.data()[(b * groups + g) * m..][..m];
                let mean = v.iter().sum::<f64>() / m as f64;
                let var = v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / m as f64;
                for (k, a) in v.iter().enumerate() {
                    let ch = g * per + k / (hw * hw);
                    let want = (a - mean) / (var + 1e-5).sqrt() * layer.weight.value.data()[ch] + layer.bias.value.data()[ch];
                    let got = y.data()[(b * groups + g) * m + k];
                    prop_assert!((got - want).abs() <= 1e-10 * want.abs().max(1.0), "{got} vs {want}");
                }
            }
        }
        // Two threads: the same output and input gradient, bit for bit.
        let r = random(y.shape().to_vec(), seed ^ 1);
        let (mut l1, mut l2) = (layer.clone(), layer.clone());
        let dx1 = l1.backward(&x, &r).unwrap();
        let (y2, dx2) = homeseek_learn::with_threads(2, || (layer.forward(&x).unwrap(), l2.backward(&x, &r).unwrap()));
        prop_assert_eq!(y.data(), y2.data());
        prop_assert_eq!(dx1.data(), dx2.data());
        for (g1, g2) in l1.weight.grad.data().iter().zip(l2.weight.grad.data()) {
            prop_assert!((g1 - g2).abs() <= 1e-12 * g1.abs().max(1.0));
        }
    }

    #[test]
    fn pooling_gradients(max in any::<bool>(), size in 1usize..3, stride in 1usize..3, hw in 3usize..6, seed in any::<u64>()) {
        use homeseek_learn::layers::{Pool2d, PoolKind};
        let pool = Pool2d { kind: if max { PoolKind::Max } else { PoolKind::Average }, size, stride };
        let x = random(vec![2, 2, hw, hw], seed);
        let y = pool.forward(&x).unwrap();
        let r = random(y.shape().to_vec(), seed ^ 1);
        let dx = pool.backward(&x, &r).unwrap();
        for k in 0..x.len() {
            let (mut p, mut m) = (x.clone(), x.clone());
            p.data_mut()[k] += H;
            m.data_mut()[k] -= H;
            let num = (project(&pool.forward(&p).unwrap(), &r) - project(&pool.forward(&m).unwrap(), &r)) / (2.0 * H);
            prop_assert!(close(num, dx.data()[k]), "dx[{k}] {num} vs {}", dx.data()[k]);
        }
    }

    #[test]
    fn embedding_gradients(count in 1usize..6, dim in 1usize..5, seed in any::<u64>()) {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut e = homeseek_learn::layers::Embedding::<f64>::new("emb", count, dim, &mut rng);
        let idx: Vec<usize> = (0..7).map(|i| (i * 5 + seed as usize) % count).collect();
        let r = random(vec![idx.len(), dim], seed ^ 1);
        e.backward(&idx, &r).unwrap();
        for k in 0..count * dim {
            let mut p = e.clone();
            p.weight.value.data_mut()[k] += H;
            let fp = project(&p.forward(&idx).unwrap(), &r);
            p.weight.value.data_mut()[k] -= 2.0 * H;
            let fm = project(&p.forward(&idx).unwrap(), &r);
            prop_assert!(close((fp - fm) / (2.0 * H), e.weight.grad.data()[k]));
        }
        prop_assert!(e.forward(&[count]).is_err());
    }
}

#[test]
fn the_categorical_head_starts_nearly_uniform() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let head = homeseek_learn::layers::categorical_head::<f64, _>("action", 64, 6, &mut rng);
    let x = random(vec![8, 64], 2);
    let z = head.forward(&x).unwrap();
    assert!(
        z.data().iter().all(|v| v.abs() < 0.1),
        "logits stay small with gain 0.01"
    );
    assert!(head.bias.value.data().iter().all(|&b| b == 0.0));
}
