//! [`PolicyConfig`]: a policy's architecture, what a checkpoint stores to
//! rebuild it, the presets of the paper's two tasks, and the bounds checked
//! before anything is allocated.

use alloc::format;
use alloc::string::String;

use serde::{Deserialize, Serialize};

use crate::error::LearnError;

/// The largest single size (channels, units, pixels a side, vocabulary) a
/// [`PolicyConfig`] may have.
pub const MAX_SIZE: usize = 1 << 16;
/// The most parameters a [`PolicyConfig`] may describe (1 GiB of `f32`).
pub const MAX_PARAMETERS: u64 = 1 << 28;

/// A policy's architecture: everything a checkpoint needs to rebuild it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    /// Size of the action space (6 ObjectNav, 9 Pick-and-Place).
    pub actions: usize,
    /// Input image height and width.
    pub image_size: [usize; 2],
    /// Use an RGB encoder (3 channels).
    pub rgb: bool,
    /// Use a depth encoder (1 channel).
    pub depth: bool,
    /// Use a semantic goal-mask encoder (1 channel) and the "goal in view"
    /// fraction of its pixels.
    pub semantic_mask: bool,
    /// Output channels of each conv layer (kernel 3, stride 2, padding 1),
    /// each followed by GroupNorm and ReLU.
    pub cnn_channels: Vec<usize>,
    /// GroupNorm groups (must divide every channel count; 0 for none).
    pub cnn_groups: usize,
    /// Each encoder's output after its linear layer and ReLU.
    pub visual_features: usize,
    /// Width of the GPS, compass, goal and previous-action embeddings (32).
    pub embed: usize,
    /// Embed a 2-D GPS reading.
    pub gps: bool,
    /// Embed the compass as `[cos, sin]`.
    pub compass: bool,
    /// Number of goal categories to embed (0: no goal input).
    pub goal_categories: usize,
    /// Instruction vocabulary size (0: no instruction).
    pub instruction_vocab: usize,
    /// Instruction LSTM hidden size.
    pub instruction_hidden: usize,
    /// GRU hidden size.
    pub hidden: usize,
    /// GRU layers.
    pub layers: usize,
}

impl PolicyConfig {
    /// The ObjectNav policy, sized for CPU training: RGB, depth and the
    /// semantic goal mask at 64×64 through [32, 32, 32] convolutions, GPS,
    /// compass, MP3D's 21 goal categories, previous action, a 2-layer
    /// 512-unit GRU, 6 actions.
    pub fn objectnav() -> Self {
        PolicyConfig {
            actions: 6,
            image_size: [64, 64],
            rgb: true,
            depth: true,
            semantic_mask: true,
            cnn_channels: vec![32, 32, 32],
            cnn_groups: 8,
            visual_features: 256,
            embed: 32,
            gps: true,
            compass: true,
            goal_categories: 21,
            instruction_vocab: 0,
            instruction_hidden: 0,
            hidden: 512,
            layers: 2,
        }
    }

    /// The Pick-and-Place policy: instruction LSTM over `vocab` tokens, RGB,
    /// depth, previous action, a 2-layer 512-unit GRU, 9 actions.
    pub fn pickplace(vocab: usize) -> Self {
        PolicyConfig {
            actions: 9,
            semantic_mask: false,
            gps: false,
            compass: false,
            goal_categories: 0,
            instruction_vocab: vocab,
            instruction_hidden: 128,
            ..PolicyConfig::objectnav()
        }
    }

    /// Checks the sizes.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |m: String| Err(LearnError::Config(m));
        if self.actions == 0 || self.hidden == 0 || self.layers == 0 {
            return bad(format!(
                "actions {}, hidden {} and layers {} must be positive",
                self.actions, self.hidden, self.layers
            ));
        }
        let visual = self.rgb || self.depth || self.semantic_mask;
        if visual && (self.cnn_channels.is_empty() || self.visual_features == 0) {
            return bad("image encoders need conv channels and visual_features".into());
        }
        if self.cnn_groups > 0 && self.cnn_channels.iter().any(|c| c % self.cnn_groups != 0) {
            return bad(format!(
                "cnn_groups {} must divide every channel count {:?}",
                self.cnn_groups, self.cnn_channels
            ));
        }
        if self.instruction_vocab > 0 && self.instruction_hidden == 0 {
            return bad("an instruction needs instruction_hidden > 0".into());
        }
        // A checkpoint's config comes from a file: sizes that no machine
        // could allocate are refused here, before any tensor is made.
        let sizes = [
            self.actions,
            self.image_size[0],
            self.image_size[1],
            self.visual_features,
            self.embed,
            self.goal_categories,
            self.instruction_vocab,
            self.instruction_hidden,
            self.hidden,
        ];
        if sizes
            .iter()
            .chain(&self.cnn_channels)
            .any(|&s| s > MAX_SIZE)
            || self.layers > 64
            || self.cnn_channels.len() > 64
        {
            return bad(format!(
                "a size is over {MAX_SIZE} (or over 64 layers): {self:?}"
            ));
        }
        let params = self.parameter_bound();
        if params > MAX_PARAMETERS {
            return bad(format!(
                "the policy would have about {params} parameters, over the {MAX_PARAMETERS} limit"
            ));
        }
        Ok(())
    }

    /// An upper bound on the parameter count (saturating), for
    /// [`PolicyConfig::validate`].
    fn parameter_bound(&self) -> u64 {
        let m = |a: usize, b: usize| (a as u64).saturating_mul(b as u64);
        let mut total: u64 = 0;
        let mut add = |x: u64| total = total.saturating_add(x);
        // Each convolution has stride 2.
        let side = |s: usize| self.cnn_channels.iter().fold(s, |s, _| s.div_ceil(2));
        let pixels = m(side(self.image_size[0]), side(self.image_size[1]));
        for input in [(self.rgb, 3), (self.depth, 1), (self.semantic_mask, 1)] {
            if !input.0 {
                continue;
            }
            let mut c_in = input.1;
            for &c in &self.cnn_channels {
                add(m(c_in, c).saturating_mul(9).saturating_add(3 * c as u64));
                c_in = c;
            }
            add(pixels.saturating_mul(m(c_in, self.visual_features)));
        }
        add(m(self.goal_categories + self.actions + 8, self.embed));
        add(m(self.instruction_vocab, self.embed));
        add(m(
            self.instruction_hidden,
            self.embed + self.instruction_hidden,
        )
        .saturating_mul(4));
        let width = self.feature_size().saturating_add(self.hidden);
        add(m(width, self.hidden)
            .saturating_mul(3)
            .saturating_mul(self.layers as u64));
        add(m(self.hidden, self.actions));
        total
    }

    /// Width of the GRU's input.
    pub fn feature_size(&self) -> usize {
        let images = [self.rgb, self.depth, self.semantic_mask]
            .iter()
            .filter(|&&b| b)
            .count();
        images * self.visual_features
            + usize::from(self.semantic_mask)
            + self.embed
                * (usize::from(self.gps)
                    + usize::from(self.compass)
                    + usize::from(self.goal_categories > 0)
                    + 1)
            + if self.instruction_vocab > 0 {
                self.instruction_hidden
            } else {
                0
            }
    }
}
