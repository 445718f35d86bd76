//! navsim: a fast headless 2D LiDAR navigation world.
