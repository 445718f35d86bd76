//! Top-down pictures of a navigation world.
