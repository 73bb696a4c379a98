//! The paper's recurrent policies, built from one serialisable config: CNN
//! encoders for RGB, depth and the semantic goal mask, embeddings of GPS,
//! compass, goal category, previous action and the instruction, a
//! multi-layer GRU, and a categorical action head.
//!
//! Inputs arrive as tensors ([`PolicyInput`]); the crate knows nothing of the
//! simulator. Rows are time-major: row `t · N + n` is step `t` of sequence `n`.

use alloc::format;
use alloc::vec;
use alloc::vec::Vec;

use rand_core::Rng;

use crate::error::LearnError;
use crate::layers::{Embedding, Gru, GruOutput, Linear, Lstm, LstmOutput, categorical_head};
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

mod config;
mod encoder;
mod input;

pub use config::{MAX_PARAMETERS, MAX_SIZE, PolicyConfig};
pub use encoder::CnnEncoder;
use encoder::EncoderCache;
pub use input::PolicyInput;

/// A recurrent policy.
#[derive(Clone, Debug)]
pub struct Policy<T: Real = f32> {
    config: PolicyConfig,
    rgb: Option<CnnEncoder<T>>,
    depth: Option<CnnEncoder<T>>,
    semantic: Option<CnnEncoder<T>>,
    gps: Option<Linear<T>>,
    compass: Option<Linear<T>>,
    goal: Option<Embedding<T>>,
    prev_action: Embedding<T>,
    tokens: Option<Embedding<T>>,
    instruction: Option<Lstm<T>>,
    gru: Gru<T>,
    head: Linear<T>,
}

/// What [`Policy::forward`] returns: logits `[T, N, A]`, the final hidden
/// state `[layers, N, H]`, and the cache for [`Policy::backward`].
pub type Forward<T> = (Tensor<T>, Tensor<T>, PolicyCache<T>);

/// What [`Policy::forward`] keeps for [`Policy::backward`].
pub struct PolicyCache<T: Real = f32> {
    encoders: [Option<EncoderCache<T>>; 3],
    compass_in: Option<Tensor<T>>,
    token_rows: Option<(Vec<usize>, Tensor<T>)>,
    instruction: Option<LstmOutput<T>>,
    gru: GruOutput<T>,
    top: Tensor<T>,
    masks: Vec<T>,
    steps: usize,
    envs: usize,
}

impl<T: Real> Policy<T> {
    /// A freshly initialised policy (the reference's schemes: PyTorch
    /// defaults for convolutions and linear layers, orthogonal GRU weights
    /// with zero biases, an action head of gain 0.01).
    pub fn new<R: Rng + ?Sized>(config: &PolicyConfig, rng: &mut R) -> Result<Self, LearnError> {
        config.validate()?;
        let enc = |name: &str,
                   on: bool,
                   ch: usize,
                   rng: &mut R|
         -> Result<Option<CnnEncoder<T>>, LearnError> {
            if on {
                Ok(Some(CnnEncoder::new(name, ch, config, rng)?))
            } else {
                Ok(None)
            }
        };
        let rgb = enc("rgb_encoder", config.rgb, 3, rng)?;
        let depth = enc("depth_encoder", config.depth, 1, rng)?;
        let semantic = enc("sem_encoder", config.semantic_mask, 1, rng)?;
        let e = config.embed;
        let gps = config.gps.then(|| Linear::new("gps_embedding", 2, e, rng));
        let compass = config
            .compass
            .then(|| Linear::new("compass_embedding", 2, e, rng));
        let goal = (config.goal_categories > 0)
            .then(|| Embedding::new("obj_categories_embedding", config.goal_categories, e, rng));
        let prev_action = Embedding::new("prev_action_embedding", config.actions + 1, e, rng);
        let (tokens, instruction) = if config.instruction_vocab > 0 {
            (
                Some(Embedding::new(
                    "instruction_embedding",
                    config.instruction_vocab,
                    e,
                    rng,
                )),
                Some(Lstm::new(
                    "instruction_encoder",
                    e,
                    config.instruction_hidden,
                    rng,
                )),
            )
        } else {
            (None, None)
        };
        let gru = Gru::new(
            "state_encoder.rnn",
            config.feature_size(),
            config.hidden,
            config.layers,
            rng,
        );
        let head = categorical_head(
            "action_distribution.linear",
            config.hidden,
            config.actions,
            rng,
        );
        Ok(Policy {
            config: config.clone(),
            rgb,
            depth,
            semantic,
            gps,
            compass,
            goal,
            prev_action,
            tokens,
            instruction,
            gru,
            head,
        })
    }

    /// The config it was built from.
    pub fn config(&self) -> &PolicyConfig {
        &self.config
    }

    /// A zero hidden state for `envs` sequences, `[layers, N, H]`.
    pub fn initial_hidden(&self, envs: usize) -> Tensor<T> {
        Tensor::zeros(vec![self.config.layers, envs, self.config.hidden])
    }

    fn check(&self, x: &PolicyInput<T>) -> Result<usize, LearnError> {
        let rows = x.steps * x.envs;
        let [h, w] = self.config.image_size;
        let img =
            |t: &Option<Tensor<T>>, on: bool, ch: usize, what: &str| -> Result<(), LearnError> {
                match (t, on) {
                    (Some(t), true) => t.expect_shape(&[rows, ch, h, w], what),
                    (None, false) => Ok(()),
                    (None, true) => Err(LearnError::Shape(format!("the policy needs {what}"))),
                    (Some(_), false) => {
                        Err(LearnError::Shape(format!("the policy takes no {what}")))
                    }
                }
            };
        img(&x.rgb, self.config.rgb, 3, "rgb")?;
        img(&x.depth, self.config.depth, 1, "depth")?;
        img(
            &x.semantic_mask,
            self.config.semantic_mask,
            1,
            "semantic_mask",
        )?;
        let len = |n: Option<usize>, on: bool, what: &str| -> Result<(), LearnError> {
            match (n, on) {
                (Some(n), true) if n == rows => Ok(()),
                (None, false) => Ok(()),
                (Some(n), true) => Err(LearnError::Shape(format!(
                    "{what} has {n} rows, expected {rows}"
                ))),
                (None, true) => Err(LearnError::Shape(format!("the policy needs {what}"))),
                (Some(_), false) => Err(LearnError::Shape(format!("the policy takes no {what}"))),
            }
        };
        if let Some(g) = &x.gps {
            g.expect_shape(&[rows, 2], "gps")?;
        }
        len(x.gps.as_ref().map(|g| g.shape()[0]), self.config.gps, "gps")?;
        len(
            x.compass.as_ref().map(Vec::len),
            self.config.compass,
            "compass",
        )?;
        len(
            x.goal.as_ref().map(Vec::len),
            self.config.goal_categories > 0,
            "goal",
        )?;
        len(Some(x.prev_action.len()), true, "prev_action")?;
        len(Some(x.masks.len()), true, "masks")?;
        if let Some(g) = &x.goal
            && let Some(bad) = g.iter().find(|&&g| g >= self.config.goal_categories)
        {
            return Err(LearnError::Shape(format!(
                "goal id {bad} out of range (0..{})",
                self.config.goal_categories
            )));
        }
        if let Some(bad) = x.prev_action.iter().find(|&&a| a > self.config.actions) {
            return Err(LearnError::Shape(format!(
                "previous action {bad} out of range (0..={})",
                self.config.actions
            )));
        }
        match (&x.instruction, self.config.instruction_vocab > 0) {
            (Some((tokens, lengths)), true) => {
                if lengths.len() != x.envs {
                    return Err(LearnError::Shape(format!(
                        "{} instruction lengths for {} sequences",
                        lengths.len(),
                        x.envs
                    )));
                }
                if x.envs > 0 && tokens.len() % x.envs != 0 {
                    return Err(LearnError::Shape(
                        "instruction tokens are not [N, L]".into(),
                    ));
                }
                if let Some(t) = tokens.iter().find(|&&t| t >= self.config.instruction_vocab) {
                    return Err(LearnError::Shape(format!(
                        "instruction token {t} out of range"
                    )));
                }
            }
            (None, false) => {}
            (None, true) => {
                return Err(LearnError::Shape("the policy needs an instruction".into()));
            }
            (Some(_), false) => {
                return Err(LearnError::Shape("the policy takes no instruction".into()));
            }
        }
        Ok(rows)
    }

    /// Logits `[T, N, A]` and the final hidden state, from `h0: [layers, N, H]`.
    pub fn forward(&self, x: &PolicyInput<T>, h0: &Tensor<T>) -> Result<Forward<T>, LearnError> {
        let rows = self.check(x)?;
        let f = self.config.feature_size();
        let mut feats = Tensor::zeros(vec![x.steps, x.envs, f]);
        let mut col = 0;
        let put = |feats: &mut Tensor<T>, block: &Tensor<T>, width: usize, col: &mut usize| {
            for r in 0..rows {
                feats.data_mut()[r * f + *col..][..width]
                    .copy_from_slice(&block.data()[r * width..][..width]);
            }
            *col += width;
        };
        let mut encoders: [Option<EncoderCache<T>>; 3] = [None, None, None];
        let vf = self.config.visual_features;
        for (k, (enc, img)) in [
            (&self.rgb, &x.rgb),
            (&self.depth, &x.depth),
            (&self.semantic, &x.semantic_mask),
        ]
        .into_iter()
        .enumerate()
        {
            if let (Some(enc), Some(img)) = (enc, img) {
                let (out, cache) = enc.forward(img)?;
                put(&mut feats, &out, vf, &mut col);
                encoders[k] = Some(cache);
            }
        }
        if let Some(mask) = &x.semantic_mask {
            // The "goal in view" fraction: a constant input, no parameters.
            let per = mask.len() / rows.max(1);
            let frac: Vec<T> = (0..rows)
                .map(|r| {
                    let s: f64 = mask.data()[r * per..][..per]
                        .iter()
                        .map(|v| v.to_f64())
                        .sum();
                    T::from_f64(s / per as f64)
                })
                .collect();
            put(
                &mut feats,
                &Tensor::from_vec(vec![rows, 1], frac)?,
                1,
                &mut col,
            );
        }
        let e = self.config.embed;
        if let (Some(l), Some(g)) = (&self.gps, &x.gps) {
            put(&mut feats, &l.forward(g)?, e, &mut col);
        }
        let mut compass_in = None;
        if let (Some(l), Some(c)) = (&self.compass, &x.compass) {
            let cs: Vec<T> = c
                .iter()
                .flat_map(|a| {
                    let a = a.to_f64();
                    [T::from_f64(a.cos()), T::from_f64(a.sin())]
                })
                .collect();
            let inp = Tensor::from_vec(vec![rows, 2], cs)?;
            put(&mut feats, &l.forward(&inp)?, e, &mut col);
            compass_in = Some(inp);
        }
        if let (Some(emb), Some(g)) = (&self.goal, &x.goal) {
            put(&mut feats, &emb.forward(g)?, e, &mut col);
        }
        put(
            &mut feats,
            &self.prev_action.forward(&x.prev_action)?,
            e,
            &mut col,
        );
        let (mut token_rows, mut instruction) = (None, None);
        if let (Some(emb), Some(lstm), Some((tokens, lengths))) =
            (&self.tokens, &self.instruction, &x.instruction)
        {
            let l = tokens.len().checked_div(x.envs).unwrap_or(0);
            // [N, L] tokens → [L, N, E] time-major embeddings.
            let order: Vec<usize> = (0..l)
                .flat_map(|t| (0..x.envs).map(move |n| tokens[n * l + t]))
                .collect();
            let embedded = emb.forward(&order)?;
            let seq = Tensor::from_vec(vec![l, x.envs, e], embedded.data().to_vec())?;
            let out = lstm.forward(&seq, lengths)?;
            let hi = self.config.instruction_hidden;
            let mut block = Tensor::zeros(vec![rows, hi]);
            for r in 0..rows {
                let n = r % x.envs;
                block.data_mut()[r * hi..][..hi]
                    .copy_from_slice(&out.hidden.data()[n * hi..][..hi]);
            }
            put(&mut feats, &block, hi, &mut col);
            token_rows = Some((order, seq));
            instruction = Some(out);
        }
        debug_assert_eq!(col, f);
        let gru = self.gru.forward(&feats, h0, &x.masks)?;
        let top = Tensor::from_vec(vec![rows, self.config.hidden], gru.output.data().to_vec())?;
        let logits = self.head.forward(&top)?;
        let logits = Tensor::from_vec(
            vec![x.steps, x.envs, self.config.actions],
            logits.data().to_vec(),
        )?;
        let hidden = gru.hidden.clone();
        Ok((
            logits,
            hidden,
            PolicyCache {
                encoders,
                compass_in,
                token_rows,
                instruction,
                gru,
                top,
                masks: x.masks.clone(),
                steps: x.steps,
                envs: x.envs,
            },
        ))
    }

    /// Accumulates parameter gradients for `d_logits: [T, N, A]` (the final
    /// hidden state is carried on detached, as in truncated BPTT).
    pub fn backward(
        &mut self,
        x: &PolicyInput<T>,
        cache: &PolicyCache<T>,
        d_logits: &Tensor<T>,
    ) -> Result<(), LearnError> {
        let rows = cache.steps * cache.envs;
        let a = self.config.actions;
        d_logits.expect_shape(&[cache.steps, cache.envs, a], "logit gradient")?;
        let dz = Tensor::from_vec(vec![rows, a], d_logits.data().to_vec())?;
        let dtop = self.head.backward(&cache.top, &dz)?;
        let dout = Tensor::from_vec(
            vec![cache.steps, cache.envs, self.config.hidden],
            dtop.data().to_vec(),
        )?;
        let d_hidden = Tensor::zeros(vec![self.config.layers, cache.envs, self.config.hidden]);
        let (dfeat, _) = self
            .gru
            .backward(&cache.gru, &cache.masks, &dout, &d_hidden)?;
        let f = self.config.feature_size();
        let mut col = 0;
        let take = |width: usize, col: &mut usize| -> Tensor<T> {
            let mut t = Tensor::zeros(vec![rows, width]);
            for r in 0..rows {
                t.data_mut()[r * width..][..width]
                    .copy_from_slice(&dfeat.data()[r * f + *col..][..width]);
            }
            *col += width;
            t
        };
        let vf = self.config.visual_features;
        let mut encs = [&mut self.rgb, &mut self.depth, &mut self.semantic];
        for (k, enc) in encs.iter_mut().enumerate() {
            if let (Some(enc), Some(c)) = (enc.as_mut(), cache.encoders[k].as_ref()) {
                let d = take(vf, &mut col);
                enc.backward(c, &d, false)?;
            }
        }
        if self.config.semantic_mask {
            col += 1; // the goal-in-view fraction has no parameters
        }
        let e = self.config.embed;
        if let (Some(l), Some(g)) = (self.gps.as_mut(), x.gps.as_ref()) {
            let d = take(e, &mut col);
            l.backward(g, &d)?;
        }
        if let (Some(l), Some(c)) = (self.compass.as_mut(), cache.compass_in.as_ref()) {
            let d = take(e, &mut col);
            l.backward(c, &d)?;
        }
        if let (Some(emb), Some(g)) = (self.goal.as_mut(), x.goal.as_ref()) {
            let d = take(e, &mut col);
            emb.backward(g, &d)?;
        }
        let d = take(e, &mut col);
        self.prev_action.backward(&x.prev_action, &d)?;
        if let (Some(emb), Some(lstm), Some((order, _)), Some(out)) = (
            self.tokens.as_mut(),
            self.instruction.as_mut(),
            cache.token_rows.as_ref(),
            cache.instruction.as_ref(),
        ) {
            let hi = self.config.instruction_hidden;
            let d = take(hi, &mut col);
            // Each sequence's instruction feeds all its steps: sum them.
            let mut dh = Tensor::zeros(vec![cache.envs, hi]);
            for r in 0..rows {
                let n = r % cache.envs;
                for j in 0..hi {
                    dh.data_mut()[n * hi + j] += d.data()[r * hi + j];
                }
            }
            let dseq = lstm.backward(out, &dh)?;
            let demb = Tensor::from_vec(vec![order.len(), e], dseq.data().to_vec())?;
            emb.backward(order, &demb)?;
        }
        debug_assert_eq!(col, f);
        Ok(())
    }

    /// One step for `envs` environments: the action per environment, greedy
    /// (`rng = None`) or sampled from the softmax; updates `hidden` in place.
    pub fn act<R: Rng + ?Sized>(
        &self,
        x: &PolicyInput<T>,
        hidden: &mut Tensor<T>,
        rng: Option<&mut R>,
    ) -> Result<Vec<usize>, LearnError> {
        if x.steps != 1 {
            return Err(LearnError::Shape(format!(
                "act takes one step, got {}",
                x.steps
            )));
        }
        let (logits, h, _) = self.forward(x, hidden)?;
        *hidden = h;
        let a = self.config.actions;
        let mut rng = rng;
        Ok((0..x.envs)
            .map(|n| {
                let l = &logits.data()[n * a..][..a];
                match rng.as_deref_mut() {
                    None => (0..a)
                        .max_by(|&i, &j| l[i].to_f64().total_cmp(&l[j].to_f64()).then(j.cmp(&i)))
                        .unwrap_or(0),
                    Some(r) => {
                        let m = l
                            .iter()
                            .map(|v| v.to_f64())
                            .fold(f64::NEG_INFINITY, f64::max);
                        let p: Vec<f64> = l.iter().map(|v| (v.to_f64() - m).exp()).collect();
                        let total: f64 = p.iter().sum();
                        let mut u = crate::init::unit(r) * total;
                        for (i, pi) in p.iter().enumerate() {
                            if u < *pi {
                                return i;
                            }
                            u -= pi;
                        }
                        a - 1
                    }
                }
            })
            .collect())
    }
}

impl<T: Real> core::fmt::Debug for PolicyCache<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PolicyCache")
            .field("steps", &self.steps)
            .field("envs", &self.envs)
            .finish_non_exhaustive()
    }
}

impl<T: Real> Module<T> for Policy<T> {
    fn params(&self) -> Vec<&Param<T>> {
        let mut v = Vec::new();
        for enc in [&self.rgb, &self.depth, &self.semantic]
            .into_iter()
            .flatten()
        {
            v.extend(enc.params());
        }
        for l in [&self.gps, &self.compass].into_iter().flatten() {
            v.extend(l.params());
        }
        if let Some(g) = &self.goal {
            v.extend(g.params());
        }
        v.extend(self.prev_action.params());
        if let Some(t) = &self.tokens {
            v.extend(t.params());
        }
        if let Some(l) = &self.instruction {
            v.extend(l.params());
        }
        v.extend(self.gru.params());
        v.extend(self.head.params());
        v
    }

    fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        let mut v = Vec::new();
        for enc in [&mut self.rgb, &mut self.depth, &mut self.semantic]
            .into_iter()
            .flatten()
        {
            v.extend(enc.params_mut());
        }
        for l in [&mut self.gps, &mut self.compass].into_iter().flatten() {
            v.extend(l.params_mut());
        }
        if let Some(g) = &mut self.goal {
            v.extend(g.params_mut());
        }
        v.extend(self.prev_action.params_mut());
        if let Some(t) = &mut self.tokens {
            v.extend(t.params_mut());
        }
        if let Some(l) = &mut self.instruction {
            v.extend(l.params_mut());
        }
        v.extend(self.gru.params_mut());
        v.extend(self.head.params_mut());
        v
    }
}
