//! Task space.
