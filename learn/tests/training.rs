//! The loss, the optimiser, inflection weights, and a learning test.

use homeseek_learn::layers::{Linear, Relu};
use homeseek_learn::loss::{inflection_coefficient, inflection_weights, weighted_cross_entropy};
use homeseek_learn::optim::{Adam, clip_grad_norm};
use homeseek_learn::{LearnError, Module, Param, Tensor};
use rand_core::SeedableRng;

#[test]
fn inflection_weights_mark_exactly_the_label_changes() {
    let labels = [1, 1, 1, 2, 2, 3, 1, 1];
    let w = inflection_weights(&labels, 3.5);
    for t in 0..labels.len() {
        let change = t > 0 && labels[t] != labels[t - 1];
        assert_eq!(w[t], if change { 3.5 } else { 1.0 }, "step {t}");
    }
    // 8 actions, 1 start + 3 changes = 4 inflections.
    assert_eq!(inflection_coefficient([&labels[..]]).unwrap(), 2.0);
    let two: [&[usize]; 2] = [&[0, 0, 0], &[1, 2]];
    assert_eq!(inflection_coefficient(two).unwrap(), 5.0 / 3.0);
    assert!(inflection_coefficient(std::iter::empty::<&[usize]>()).is_err());
}

#[test]
fn the_loss_is_normalised_per_trajectory_and_guards_empty_columns() {
    // Uniform logits: CE = ln(4) at every step, whatever the weights.
    let logits = Tensor::<f64>::zeros(vec![3, 2, 4]);
    let labels = [0, 1, 2, 3, 0, 1];
    let (loss, _) =
        weighted_cross_entropy(&logits, &labels, &[1.0, 2.0, 3.0, 0.5, 1.0, 7.0]).unwrap();
    assert!((loss - 4f64.ln()).abs() < 1e-12);
    // A column of zero weight (padding) is left out, not divided by zero.
    let (loss, g) =
        weighted_cross_entropy(&logits, &labels, &[1.0, 0.0, 1.0, 0.0, 1.0, 0.0]).unwrap();
    assert!((loss - 4f64.ln()).abs() < 1e-12);
    assert!(g.data().iter().all(|v| v.is_finite()));
    let (loss, g) = weighted_cross_entropy(&logits, &labels, &[0.0; 6]).unwrap();
    assert_eq!(loss, 0.0);
    assert!(g.data().iter().all(|&v| v == 0.0));
    // Bad input.
    assert!(matches!(
        weighted_cross_entropy(&logits, &[0, 1, 2, 9, 0, 1], &[1.0; 6]),
        Err(LearnError::Label { label: 9, .. })
    ));
    assert!(matches!(
        weighted_cross_entropy(&logits, &[0, 1], &[1.0; 6]),
        Err(LearnError::Shape(_))
    ));
}

#[test]
fn adam_matches_the_update_rule_and_clipping_caps_the_norm() {
    let mut p = Param::new("w", Tensor::from_vec(vec![2], vec![1.0f64, -1.0]).unwrap());
    p.grad = Tensor::from_vec(vec![2], vec![0.5, -2.0]).unwrap();
    let mut adam = Adam::new(0.1);
    adam.step(&mut [&mut p]).unwrap();
    // First step: m̂ = g, v̂ = g², so the update is lr · g / (|g| + eps).
    for (x, (x0, g)) in p.value.data().iter().zip([(1.0f64, 0.5f64), (-1.0, -2.0)]) {
        assert!((x - (x0 - 0.1 * g / (g.abs() + 1e-5))).abs() < 1e-12);
    }
    p.grad = Tensor::from_vec(vec![2], vec![3.0, 4.0]).unwrap();
    let norm = clip_grad_norm(&mut [&mut p], 0.2);
    assert_eq!(norm, 5.0);
    let clipped = (p.grad.data()[0].powi(2) + p.grad.data()[1].powi(2)).sqrt();
    assert!((clipped - 0.2).abs() < 1e-6);
}

/// A two-layer network learns a labelling no linear model can (XOR-like
/// quadrants) with the weighted loss and Adam.
#[test]
fn a_small_network_learns() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let mut l1 = Linear::<f32>::new("l1", 2, 16, &mut rng);
    let mut l2 = Linear::<f32>::new("l2", 16, 2, &mut rng);
    let pts: Vec<[f32; 2]> = (0..64)
        .map(|i| [((i % 8) as f32 - 3.5) / 3.5, ((i / 8) as f32 - 3.5) / 3.5])
        .collect();
    let labels: Vec<usize> = pts
        .iter()
        .map(|p| ((p[0] > 0.0) ^ (p[1] > 0.0)) as usize)
        .collect();
    let x = Tensor::from_vec(vec![64, 2], pts.iter().flatten().copied().collect()).unwrap();
    let mut adam = Adam::new(0.01);
    let mut first = None;
    let mut last = 0.0;
    for _ in 0..600 {
        l1.zero_grad();
        l2.zero_grad();
        let h = l1.forward(&x).unwrap();
        let a = Relu.forward(&h);
        let z = l2.forward(&a).unwrap();
        let logits = Tensor::from_vec(vec![64, 1, 2], z.data().to_vec()).unwrap();
        let (loss, g) = weighted_cross_entropy(&logits, &labels, &[1.0; 64]).unwrap();
        first.get_or_insert(loss);
        last = loss;
        let dz = Tensor::from_vec(vec![64, 2], g.data().to_vec()).unwrap();
        let da = l2.backward(&a, &dz).unwrap();
        let dh = Relu.backward(&h, &da).unwrap();
        l1.backward(&x, &dh).unwrap();
        let mut params: Vec<&mut Param<f32>> =
            l1.params_mut().into_iter().chain(l2.params_mut()).collect();
        adam.step(&mut params).unwrap();
    }
    let z = l2.forward(&Relu.forward(&l1.forward(&x).unwrap())).unwrap();
    let correct = (0..64)
        .filter(|&i| (z.data()[2 * i + 1] > z.data()[2 * i]) as usize == labels[i])
        .count();
    assert!(
        last < 0.1 * first.unwrap(),
        "loss {} -> {last}",
        first.unwrap()
    );
    assert_eq!(correct, 64, "accuracy {correct}/64");
}
