//! # homeseek-tasks
//!
//! ObjectNav and Pick-and-Place: rules, episodes and datasets, measures,
//! demonstrators and the `Env` that composes the simulator crates. Its issue
//! has not landed yet: see README.md.
