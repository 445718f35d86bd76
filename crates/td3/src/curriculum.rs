//! The adaptive goal curriculum: goals start close and move out as the agent succeeds.
//!
//! DESIGN.md's finding: a fixed schedule (3 → 10 m) never learned, while "start at 1.5 m,
//! +0.5 m once 12 of the last 20 training episodes succeed" did.

use std::collections::VecDeque;

/// Goal radius that grows with training success.
#[derive(Clone, Debug, PartialEq)]
pub struct Curriculum {
    radius: Option<f64>,
    step: f64,
    window: usize,
    needed: usize,
    recent: VecDeque<bool>,
}

impl Curriculum {
    /// Starts at `start` m (0 = no curriculum: goals anywhere), growing by `step` once
    /// `needed` of the last `window` episodes succeed.
    pub fn new(start: f64, step: f64, window: usize, needed: usize) -> Self {
        Curriculum {
            radius: (start > 0.0).then_some(start),
            step,
            window,
            needed,
            recent: VecDeque::with_capacity(window),
        }
    }

    /// The current goal radius (`None`: anywhere).
    pub fn radius(&self) -> Option<f64> {
        self.radius
    }

    /// Records an episode's outcome; returns the new radius when it grows.
    pub fn record(&mut self, success: bool) -> Option<f64> {
        let r = self.radius?;
        if self.recent.len() == self.window {
            self.recent.pop_front();
        }
        self.recent.push_back(success);
        if self.recent.iter().filter(|s| **s).count() >= self.needed {
            self.recent.clear();
            let grown = r + self.step;
            self.radius = Some(grown);
            return Some(grown);
        }
        None
    }

    /// Sets the radius (when resuming a run).
    pub fn set_radius(&mut self, radius: Option<f64>) {
        self.radius = radius;
        self.recent.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_after_enough_successes_in_the_window() {
        let mut c = Curriculum::new(1.5, 0.5, 20, 12);
        for _ in 0..8 {
            assert_eq!(c.record(false), None);
        }
        for k in 0..12 {
            let grown = c.record(true);
            assert_eq!(grown.is_some(), k == 11, "after {} successes", k + 1);
        }
        assert_eq!(c.radius(), Some(2.0));
        // The window restarted: 11 more successes are not enough.
        for _ in 0..11 {
            assert_eq!(c.record(true), None);
        }
        assert_eq!(c.record(true), Some(2.5));
        // Old failures slide out of the window.
        let mut c = Curriculum::new(1.0, 1.0, 4, 3);
        for s in [false, false, true, true] {
            assert_eq!(c.record(s), None);
        }
        assert_eq!(c.record(true), Some(2.0));
        assert_eq!(Curriculum::new(0.0, 0.5, 20, 12).radius(), None);
    }
}
