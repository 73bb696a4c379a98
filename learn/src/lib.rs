//! # homeseek-learn
//!
//! Tensors, layers with hand-written backward passes on faer, the CNN+GRU
//! policies, behaviour cloning with inflection weighting and checkpoints. It
//! knows nothing of the simulator. Its issue has not landed yet: see README.md.
