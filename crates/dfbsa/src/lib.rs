//! DFB-SA laser spiking neurons (Yamada model).
pub mod detect;
pub mod drive;
pub mod error;
pub mod integrate;
pub mod model;
pub mod neuron;
pub mod noise;
pub mod params;
pub mod sim;
