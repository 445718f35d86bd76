//! Spike detection: on the simulated output S − S_ext, or on any sampled power trace.
//!
//! A spike starts when the signal rises through `threshold` and ends when it falls below
//! `threshold · release` (hysteresis, so ringing near the threshold is one spike). On the
//! simulated output, a crossing only counts while S itself is rising: when a strong
//! injection pulse ends, S − S_ext jumps up because S_ext drops to 0 while S decays —
//! that is leftover injected light, not a spike.
//!
//! The default threshold, 10⁶ photons, sits between sub-threshold responses (≲ 10⁵
//! photons) and spike peaks (≳ 10⁷ photons for Table 1 inside the excitable window).

/// Default detection threshold, photons.
pub const DEFAULT_THRESHOLD: f64 = 1e6;

/// Detection settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detector {
    /// Level a spike must rise through (photons, or the trace's unit).
    pub threshold: f64,
    /// A spike ends below `threshold · release`.
    pub release: f64,
}

impl Default for Detector {
    fn default() -> Self {
        Detector {
            threshold: DEFAULT_THRESHOLD,
            release: 0.5,
        }
    }
}

/// One detected spike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spike {
    /// Time of the peak, s.
    pub time: f64,
    /// Peak value (photons above injection, or the trace's unit).
    pub peak: f64,
}

/// Streaming detector for simulated output: feed it (t, S, S_ext) points in time order.
#[derive(Debug, Clone)]
pub struct OnlineDetector {
    // Crate-visible so that `crate::lanes` can run this detector on several lanes at once.
    pub(crate) det: Detector,
    pub(crate) in_spike: bool,
    pub(crate) prev_s: f64,
    pub(crate) peak: f64,
    pub(crate) peak_t: f64,
}

impl OnlineDetector {
    /// A detector that has seen nothing yet.
    pub fn new(det: Detector) -> OnlineDetector {
        OnlineDetector {
            det,
            in_spike: false,
            prev_s: f64::INFINITY,
            peak: 0.0,
            peak_t: 0.0,
        }
    }

    /// Feeds one point; returns a spike when one has just ended.
    #[inline]
    pub fn push(&mut self, t: f64, s: f64, s_ext: f64) -> Option<Spike> {
        let v = s - s_ext;
        let rising = s > self.prev_s;
        self.prev_s = s;
        if self.in_spike {
            if v > self.peak {
                self.peak = v;
                self.peak_t = t;
            }
            if v < self.det.threshold * self.det.release {
                self.in_spike = false;
                return Some(Spike {
                    time: self.peak_t,
                    peak: self.peak,
                });
            }
        } else if v >= self.det.threshold && rising {
            self.in_spike = true;
            self.peak = v;
            self.peak_t = t;
        }
        None
    }

    /// Ends the stream: returns a spike still in progress.
    pub fn finish(&mut self) -> Option<Spike> {
        if self.in_spike {
            self.in_spike = false;
            Some(Spike {
                time: self.peak_t,
                peak: self.peak,
            })
        } else {
            None
        }
    }
}

/// A spike found in a sampled trace, with its width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSpike {
    /// Time of the peak (the sample's time).
    pub time: f64,
    /// Peak value.
    pub peak: f64,
    /// Full width at half maximum, from linear interpolation between samples.
    pub fwhm: f64,
}

/// Finds spikes in a sampled trace `values` at `times` (e.g. an oscilloscope record or a
/// simulated S − S_ext) with `det`. Times must increase.
pub fn spikes_in_trace(times: &[f64], values: &[f64], det: &Detector) -> Vec<TraceSpike> {
    let n = times.len().min(values.len());
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if values[i] >= det.threshold {
            // Walk to the end of the spike, tracking the peak.
            let mut ip = i;
            while i < n && values[i] >= det.threshold * det.release {
                if values[i] > values[ip] {
                    ip = i;
                }
                i += 1;
            }
            let peak = values[ip];
            let half = 0.5 * peak;
            let cross = |a: usize, b: usize| {
                let (ta, tb, va, vb) = (times[a], times[b], values[a], values[b]);
                if vb == va {
                    ta
                } else {
                    ta + (half - va) * (tb - ta) / (vb - va)
                }
            };
            let mut l = ip;
            while l > 0 && values[l - 1] >= half {
                l -= 1;
            }
            let t_left = if l > 0 { cross(l - 1, l) } else { times[0] };
            let mut r = ip;
            while r + 1 < n && values[r + 1] >= half {
                r += 1;
            }
            let t_right = if r + 1 < n {
                cross(r, r + 1)
            } else {
                times[n - 1]
            };
            out.push(TraceSpike {
                time: times[ip],
                peak,
                fwhm: t_right - t_left,
            });
        } else {
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_spike_width_and_peak() {
        let times: Vec<f64> = (0..=20).map(|i| i as f64).collect();
        let values: Vec<f64> = times
            .iter()
            .map(|&t| (10.0 - (t - 10.0).abs()).max(0.0) * 1e6)
            .collect();
        let det = Detector {
            threshold: 2e6,
            release: 0.5,
        };
        let s = spikes_in_trace(&times, &values, &det);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].time, 10.0);
        assert_eq!(s[0].peak, 1e7);
        assert!((s[0].fwhm - 10.0).abs() < 1e-12);
    }

    #[test]
    fn injection_tail_is_not_a_spike() {
        // S follows a strong pulse, then decays after it ends: S − S_ext jumps, S falls.
        let mut d = OnlineDetector::new(Detector::default());
        assert!(d.push(0.0, 5e6, 5e6).is_none());
        assert!(d.push(1.0, 5e6, 5e6).is_none());
        assert!(d.push(2.0, 4e6, 0.0).is_none());
        assert!(d.push(3.0, 1e5, 0.0).is_none());
        assert!(d.finish().is_none());
        // A real spike: S rises through the threshold.
        assert!(d.push(4.0, 2e6, 0.0).is_none());
        assert!(d.push(5.0, 1e7, 0.0).is_none());
        let s = d.push(6.0, 1e3, 0.0).unwrap();
        assert_eq!((s.time, s.peak), (5.0, 1e7));
    }
}
