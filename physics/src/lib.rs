//! # homeseek-physics
//!
//! Rigid objects, agent collision and the magic-pointer grasp on rapier3d,
//! deterministic across targets. Its issue has not landed yet: see README.md.
