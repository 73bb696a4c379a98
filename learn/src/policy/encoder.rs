//! The image encoders of a policy: per layer a stride-2 convolution,
//! GroupNorm and a rectifier, then flatten, a linear layer and a rectifier,
//! with the hand-written backward pass through all of it.

use alloc::format;
use alloc::vec;
use alloc::vec::Vec;

use rand_core::Rng;

use super::PolicyConfig;
use crate::error::LearnError;
use crate::layers::{Conv2d, GroupNorm, Linear, Relu};
use crate::param::{Module, Param};
use crate::real::Real;
use crate::tensor::Tensor;

/// One image encoder: conv → GroupNorm → ReLU per layer, flatten, linear, ReLU.
#[derive(Clone, Debug)]
pub struct CnnEncoder<T: Real = f32> {
    convs: Vec<Conv2d<T>>,
    norms: Vec<GroupNorm<T>>,
    fc: Linear<T>,
    flat: usize,
}

pub(super) struct EncoderCache<T: Real> {
    /// Per conv layer, its input: the image, then each layer's rectified
    /// output (which also marks that rectifier's active units).
    inputs: Vec<Tensor<T>>,
    /// Per conv layer with a norm, the norm's input (the conv output).
    normed: Vec<Option<Tensor<T>>>,
    /// The last layer's rectified output, flattened: the linear layer's input.
    flat: Tensor<T>,
    /// The shape of the last conv layer's output.
    conv_out: Vec<usize>,
    /// The encoder's output (rectified), marking its active units.
    out: Tensor<T>,
}

impl<T: Real> CnnEncoder<T> {
    pub(super) fn new<R: Rng + ?Sized>(
        name: &str,
        channels_in: usize,
        cfg: &PolicyConfig,
        rng: &mut R,
    ) -> Result<Self, LearnError> {
        let (mut h, mut w) = (cfg.image_size[0], cfg.image_size[1]);
        let mut convs = Vec::new();
        let mut norms = Vec::new();
        let mut c_in = channels_in;
        for (i, &c) in cfg.cnn_channels.iter().enumerate() {
            let conv = Conv2d::new(&format!("{name}.conv{i}"), c_in, c, 3, 2, 1, rng)?;
            (h, w) = conv.output_size(h, w)?;
            convs.push(conv);
            if cfg.cnn_groups > 0 {
                norms.push(GroupNorm::new(
                    &format!("{name}.norm{i}"),
                    cfg.cnn_groups,
                    c,
                )?);
            }
            c_in = c;
        }
        let flat = c_in * h * w;
        Ok(CnnEncoder {
            convs,
            norms,
            fc: Linear::new(&format!("{name}.fc"), flat, cfg.visual_features, rng),
            flat,
        })
    }

    pub(super) fn forward(
        &self,
        x: &Tensor<T>,
    ) -> Result<(Tensor<T>, EncoderCache<T>), LearnError> {
        let rows = x.shape()[0];
        let mut inputs = vec![x.clone()];
        let mut normed = Vec::with_capacity(self.convs.len());
        for (i, conv) in self.convs.iter().enumerate() {
            let a = conv.forward(inputs.last().expect("the image"))?;
            // Rectified in place: the activations are the largest buffers.
            let mut r = match self.norms.get(i) {
                Some(norm) => {
                    let n = norm.forward(&a)?;
                    normed.push(Some(a));
                    n
                }
                None => {
                    normed.push(None);
                    a
                }
            };
            Relu.forward_in_place(&mut r);
            inputs.push(r);
        }
        let last = inputs.pop().expect("at least one conv");
        let conv_out = last.shape().to_vec();
        let flat = last.reshape(vec![rows, self.flat])?;
        let mut out = self.fc.forward(&flat)?;
        Relu.forward_in_place(&mut out);
        let cache = EncoderCache {
            inputs,
            normed,
            flat,
            conv_out,
            out: out.clone(),
        };
        Ok((out, cache))
    }

    pub(super) fn backward(
        &mut self,
        cache: &EncoderCache<T>,
        d_out: &Tensor<T>,
        need_input: bool,
    ) -> Result<(), LearnError> {
        let mut d_pre = d_out.clone();
        Relu.backward_in_place(&cache.out, &mut d_pre)?;
        let mut d = self.fc.backward(&cache.flat, &d_pre)?;
        Relu.backward_in_place(&cache.flat, &mut d)?;
        let mut d = d.reshape(cache.conv_out.clone())?;
        // `d` is the gradient at layer i's rectifier input from here on.
        for i in (0..self.convs.len()).rev() {
            let da = match (self.norms.get_mut(i), &cache.normed[i]) {
                (Some(norm), Some(a)) => norm.backward(a, &d)?,
                _ => d,
            };
            let input = &cache.inputs[i];
            if i == 0 && !need_input {
                self.convs[0].backward_params_only(input, &da)?;
                break;
            }
            d = self.convs[i].backward(input, &da)?;
            if i > 0 {
                // The input of layer i is layer i-1's rectified output.
                Relu.backward_in_place(input, &mut d)?;
            }
        }
        Ok(())
    }

    pub(super) fn params(&self) -> Vec<&Param<T>> {
        let mut v = Vec::new();
        for (i, c) in self.convs.iter().enumerate() {
            v.extend(c.params());
            if let Some(n) = self.norms.get(i) {
                v.extend(n.params());
            }
        }
        v.extend(self.fc.params());
        v
    }

    pub(super) fn params_mut(&mut self) -> Vec<&mut Param<T>> {
        let mut v = Vec::new();
        let norms = &mut self.norms;
        let mut norm_iter = norms.iter_mut();
        for c in self.convs.iter_mut() {
            v.extend(c.params_mut());
            if let Some(n) = norm_iter.next() {
                v.extend(n.params_mut());
            }
        }
        v.extend(self.fc.params_mut());
        v
    }
}
