//! # homeseek-nav
//!
//! Navmesh build, exact geodesic paths, `try_step`, islands and the greedy
//! follower (`no_std` + `alloc`). Its issue has not landed yet: see README.md.
