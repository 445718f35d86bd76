//! The paper's experiment on the simulated array: drive it with a recording, compare, and
//! count the samples that sit within the margin of the threshold.

use crate::compare::{DiscrepancyMap, Score, near_threshold};
use crate::drive::CoinferArray;
use crate::error::{Error, Result};
use crate::record::Recording;

/// What one co-inference run produced.
#[derive(Debug, Clone)]
pub struct Offline {
    /// The laser array's spikes, `[sample][channel]`.
    pub laser: Vec<Vec<bool>>,
    /// laser − expected.
    pub map: DiscrepancyMap,
    /// Counts and error rate.
    pub score: Score,
    /// Samples with |u − V_th| ≤ margin·V_th.
    pub near_threshold: usize,
    /// The margin used, relative to V_th.
    pub margin: f64,
}

/// Drives `array` with the recording's inputs and compares with its expected spikes.
pub fn run_offline(rec: &Recording, array: &CoinferArray, margin: f64) -> Result<Offline> {
    if rec.channels() != array.channels() {
        return Err(Error::Invalid(format!(
            "the recording has {} channels, the array {}",
            rec.channels(),
            array.channels()
        )));
    }
    let laser = array.drive(&rec.inputs)?;
    let map = DiscrepancyMap::new(&rec.expected, &laser)?;
    Ok(Offline {
        score: map.score(),
        near_threshold: near_threshold(&rec.inputs, rec.v_th, margin),
        laser,
        map,
        margin,
    })
}
