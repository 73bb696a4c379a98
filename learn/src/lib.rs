//! # homeseek-learn
//!
//! Behaviour cloning for embodied agents, on faer: a small dense [`Tensor`],
//! layers with hand-written backward passes ([`layers`]), the paper's
//! inflection-weighted cross-entropy ([`loss`]) and Adam with gradient-norm
//! clipping ([`optim`]). It knows nothing of the simulator: observations
//! arrive as tensors.
//!
//! Everything is generic over the scalar ([`Real`]: `f32` for training,
//! `f64` for gradient checks against finite differences).
//!
//! ```
//! use homeseek_learn::{layers::{Linear, Relu}, loss::weighted_cross_entropy, Tensor};
//! use rand_core::SeedableRng;
//! let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
//! let fc = Linear::<f32>::new("head", 4, 3, &mut rng);
//! let x = Tensor::from_vec(vec![2, 4], vec![0.5; 8]).unwrap();
//! let logits = fc.forward(&Relu.forward(&x)).unwrap();
//! // Two time steps of one trajectory: [T = 2, N = 1, A = 3].
//! let logits = Tensor::from_vec(vec![2, 1, 3], logits.data().to_vec()).unwrap();
//! let (loss, _grad) = weighted_cross_entropy(&logits, &[0, 2], &[1.0, 3.0]).unwrap();
//! assert!(loss > 0.0);
//! ```

pub mod checkpoint;
pub mod error;
pub mod init;
pub mod layers;
pub mod loss;
pub mod optim;
pub mod param;
pub mod policy;
pub mod real;
pub mod schedule;
pub mod tensor;
pub mod trainer;

extern crate alloc;

pub use error::LearnError;
pub use param::{Module, Param};
pub use policy::{Policy, PolicyConfig, PolicyInput};
pub use real::{Real, threads, with_threads};
pub use tensor::Tensor;
pub use trainer::{CHECKPOINT_FORMAT, Checkpoint, EpochStats, Trainer, TrainerConfig, Trajectory};
