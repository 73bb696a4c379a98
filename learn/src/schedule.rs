//! Learning-rate schedules of the reference trainers.

/// Linear decay from `lr` to 0 over `total` steps (ObjectNav's `LambdaLR`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearDecay {
    /// Initial rate.
    pub lr: f64,
    /// Steps until the rate reaches 0.
    pub total: u64,
}

impl LinearDecay {
    /// The rate at `step`.
    pub fn at(&self, step: u64) -> f64 {
        self.lr * (1.0 - step as f64 / self.total.max(1) as f64).max(0.0)
    }
}

/// PyTorch's `OneCycleLR` with its defaults (cosine annealing, 30% warm-up,
/// start at `max_lr / 25`, end at that over 10⁴): Pick-and-Place's schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OneCycle {
    /// Peak rate.
    pub max_lr: f64,
    /// Total steps.
    pub total: u64,
    /// Fraction of steps spent rising.
    pub pct_start: f64,
    /// `max_lr / initial rate`.
    pub div_factor: f64,
    /// `initial rate / final rate`.
    pub final_div_factor: f64,
}

impl OneCycle {
    /// PyTorch's defaults for `max_lr` over `total` steps.
    pub fn new(max_lr: f64, total: u64) -> Self {
        OneCycle {
            max_lr,
            total,
            pct_start: 0.3,
            div_factor: 25.0,
            final_div_factor: 1e4,
        }
    }

    /// The rate at `step` (PyTorch's two-phase formula).
    pub fn at(&self, step: u64) -> f64 {
        let initial = self.max_lr / self.div_factor;
        let min = initial / self.final_div_factor;
        let up_end = self.pct_start * self.total as f64 - 1.0;
        let down_end = self.total as f64 - 1.0;
        let s = step as f64;
        let cos = |start: f64, end: f64, pct: f64| {
            end + (start - end) / 2.0 * (1.0 + (core::f64::consts::PI * pct.clamp(0.0, 1.0)).cos())
        };
        if s <= up_end {
            cos(initial, self.max_lr, s / up_end.max(1e-12))
        } else {
            cos(
                self.max_lr,
                min,
                (s - up_end) / (down_end - up_end).max(1e-12),
            )
        }
    }
}
