//! # homeseek-tests
//!
//! Cross-crate integration tests live in `tests/tests/`; this library is
//! empty. See README.md.
