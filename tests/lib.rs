//! Cross-crate integration tests for edmd live in `tests/tests/`.
