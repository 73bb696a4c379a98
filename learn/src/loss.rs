//! Inflection-weighted cross-entropy, the paper's behaviour-cloning loss.

use crate::error::LearnError;
use crate::real::Real;
use crate::tensor::Tensor;

/// Per-step inflection weights for one trajectory of labels: `coef` where the
/// label the step is trained on differs from the previous step's label, 1
/// elsewhere; the first step weighs 1.
///
/// This is the alignment the paper intends. Habitat-Web's ObjectNav sensor
/// compares the *previous* two actions instead, so its weights lag the labels
/// by one step (reference notes §2.2); homeseek does not reproduce that.
///
/// ```
/// use homeseek_learn::loss::inflection_weights;
/// let w = inflection_weights(&[1, 1, 2, 2, 2, 0], 3.0);
/// assert_eq!(w, vec![1.0, 1.0, 3.0, 1.0, 1.0, 3.0]);
/// ```
pub fn inflection_weights(labels: &[usize], coef: f32) -> Vec<f32> {
    labels
        .iter()
        .enumerate()
        .map(|(t, &a)| {
            if t > 0 && labels[t - 1] != a {
                coef
            } else {
                1.0
            }
        })
        .collect()
}

/// The inflection coefficient of a dataset, `N_actions / N_inflections`, as
/// a float (the reference trainers truncated it to an integer). A
/// trajectory's first step counts as an inflection (a new label run starts),
/// which also keeps the ratio finite.
pub fn inflection_coefficient<'a>(
    trajectories: impl IntoIterator<Item = &'a [usize]>,
) -> Result<f64, LearnError> {
    let (mut actions, mut inflections) = (0usize, 0usize);
    for t in trajectories {
        if t.is_empty() {
            continue;
        }
        actions += t.len();
        inflections += 1 + t.windows(2).filter(|w| w[0] != w[1]).count();
    }
    if inflections == 0 {
        return Err(LearnError::Config(
            "no actions to compute an inflection coefficient from".into(),
        ));
    }
    Ok(actions as f64 / inflections as f64)
}

/// `mean_n( Σ_t w·CE / Σ_t w )` over logits `[T, N, A]` (time-major, as the
/// reference trainers), labels and weights `[T, N]` flattened the same way.
/// Trajectory columns whose weights sum to zero (padding) are left out of the
/// mean; with none left the loss is 0. Returns the loss and `d loss / d logits`.
pub fn weighted_cross_entropy<T: Real>(
    logits: &Tensor<T>,
    labels: &[usize],
    weights: &[T],
) -> Result<(f64, Tensor<T>), LearnError> {
    logits.expect_rank(3, "logits")?;
    let (steps, cols, classes) = (logits.shape()[0], logits.shape()[1], logits.shape()[2]);
    if labels.len() != steps * cols || weights.len() != steps * cols {
        return Err(LearnError::Shape(format!(
            "{} labels and {} weights for {steps} x {cols} steps",
            labels.len(),
            weights.len()
        )));
    }
    if let Some(i) = labels.iter().position(|&l| l >= classes) {
        return Err(LearnError::Label {
            label: labels[i],
            step: i,
            classes,
        });
    }
    let mut col_weight = vec![T::ZERO; cols];
    for (i, &w) in weights.iter().enumerate() {
        col_weight[i % cols] += w;
    }
    let live = col_weight.iter().filter(|&&w| w > T::ZERO).count();
    let mut grad = Tensor::zeros(logits.shape().to_vec());
    if live == 0 {
        return Ok((0.0, grad));
    }
    let mut loss = 0.0f64;
    for i in 0..steps * cols {
        let n = i % cols;
        if col_weight[n] <= T::ZERO {
            continue;
        }
        let z = &logits.data()[i * classes..][..classes];
        let mut max = z[0];
        for &v in z {
            max = max.max(v);
        }
        let mut sum = T::ZERO;
        for &v in z {
            sum += (v - max).exp();
        }
        let log_sum = sum.ln() + max;
        let scale = weights[i] / col_weight[n] / T::from_f64(live as f64);
        loss += (scale * (log_sum - z[labels[i]])).to_f64();
        let g = &mut grad.data_mut()[i * classes..][..classes];
        for a in 0..classes {
            let p = (z[a] - log_sum).exp();
            g[a] = scale * (p - if a == labels[i] { T::ONE } else { T::ZERO });
        }
    }
    Ok((loss, grad))
}
