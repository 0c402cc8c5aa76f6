//! Empty: Cargo resolves a package's build-dependencies only when it has a
//! build script, and the `[build-dependencies]` of this crate exist for
//! their features (see Cargo.toml).
fn main() {}
