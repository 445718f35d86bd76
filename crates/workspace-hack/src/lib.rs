//! Empty on purpose: this crate exists for its `Cargo.toml`, which `cargo hakari` writes.
//! See this crate's README.
