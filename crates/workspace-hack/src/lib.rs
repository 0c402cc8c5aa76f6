//! No code: see `Cargo.toml` and `README.md`. This crate exists for the
//! features its dependencies are asked for.
