//! Injection waveforms S_ext(t): trains of rectangular or Gaussian pulses.
//!
//! A drive tells the integrator its value and its next discontinuity, so that steps end
//! exactly on pulse edges and quiet stretches can be crossed in large steps.

use crate::error::{Error, Result};

/// Something that injects photons: S_ext(t) ≥ 0, piecewise smooth.
pub trait Drive {
    /// Injected photon number at time `t` (s). At an edge, the value just after it.
    fn s_ext(&self, t: f64) -> f64;
    /// The first time strictly after `t` where S_ext(t) may be discontinuous (or
    /// `f64::INFINITY`). Steps never cross it.
    fn next_break(&self, t: f64) -> f64;
    /// The end of the stretch from `t` on where S_ext is identically zero (`t` itself
    /// when it is not zero at `t`, or not known to stay zero). Quiet stretches may be
    /// crossed analytically ([`crate::quiet`]). The integrator asks once per piece, at its
    /// start, so the answer must hold for the whole piece (as "`t` itself" inside a pulse
    /// and "the next pulse" in a gap do).
    fn quiet_until(&self, t: f64) -> f64 {
        t
    }
    /// S_ext on the piece from `t` to [`Drive::next_break`]`(t)` in a form that is cheap to
    /// evaluate there. The integrator asks once per piece and evaluates it several times
    /// per step, instead of searching the drive for `t` at every evaluation. The default,
    /// [`Piece::Other`], falls back to [`Drive::s_ext`].
    fn piece(&self, _t: f64) -> Piece {
        Piece::Other
    }
}

/// S_ext(t) on one piece of a drive (between two breaks), as [`Drive::piece`] gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// The same value all along the piece.
    Constant(f64),
    /// Inside one pulse: `amplitude · shape.envelope(t − start, width)`.
    Pulse {
        /// Its shape.
        shape: PulseShape,
        /// Its leading edge, s.
        start: f64,
        /// Its peak, photons.
        amplitude: f64,
        /// Its width, s.
        width: f64,
    },
    /// No closed form: ask the drive.
    Other,
}

impl Piece {
    /// S_ext at `t` inside the piece (the same value `drive.s_ext(t)` gives).
    #[inline(always)]
    pub fn s_ext<D: Drive + ?Sized>(&self, drive: &D, t: f64) -> f64 {
        match *self {
            Piece::Constant(v) => v,
            Piece::Pulse {
                shape,
                start,
                amplitude,
                width,
            } => amplitude * shape.envelope(t - start, width),
            Piece::Other => drive.s_ext(t),
        }
    }
}

/// No injection.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoDrive;

impl Drive for NoDrive {
    fn s_ext(&self, _t: f64) -> f64 {
        0.0
    }
    fn next_break(&self, _t: f64) -> f64 {
        f64::INFINITY
    }
    fn quiet_until(&self, _t: f64) -> f64 {
        f64::INFINITY
    }
    fn piece(&self, _t: f64) -> Piece {
        Piece::Constant(0.0)
    }
}

/// Pulse shape of the injection (in files: `rectangular` or `gaussian`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PulseShape {
    /// Constant amplitude for `width`, zero elsewhere.
    #[default]
    Rectangular,
    /// A Gaussian of FWHM `width`, centred 1.5·width after the start and cut to
    /// [start, start + 3·width] (the cut loses < 0.2 % of the peak).
    Gaussian,
}

impl PulseShape {
    /// Length of the time span a pulse of `width` occupies.
    pub fn extent(&self, width: f64) -> f64 {
        match self {
            PulseShape::Rectangular => width,
            PulseShape::Gaussian => 3.0 * width,
        }
    }

    /// Unit-amplitude envelope at time `dt` after the start of a pulse of `width`.
    #[inline(always)]
    pub fn envelope(&self, dt: f64, width: f64) -> f64 {
        match self {
            PulseShape::Rectangular => {
                if (0.0..width).contains(&dt) {
                    1.0
                } else {
                    0.0
                }
            }
            PulseShape::Gaussian => {
                if (0.0..3.0 * width).contains(&dt) {
                    let x = (dt - 1.5 * width) / width;
                    // FWHM = width: exp(−4 ln2 · x²).
                    (-4.0 * std::f64::consts::LN_2 * x * x).exp()
                } else {
                    0.0
                }
            }
        }
    }
}

/// One injected pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// Start time, s.
    pub start: f64,
    /// Peak injected photon number S_ext.
    pub amplitude: f64,
}

/// A train of same-shape, non-overlapping pulses, all of one nominal width unless built
/// with [`PulseTrain::with_widths`] (timing jitter moves each pulse's edges).
#[derive(Debug, Clone, PartialEq)]
pub struct PulseTrain {
    shape: PulseShape,
    width: f64,
    pulses: Vec<Pulse>,
    /// Width of each pulse, in the order of `pulses`.
    widths: Vec<f64>,
    /// The first start and 1 / the mean spacing of the starts, from which
    /// [`PulseTrain::index_at`] guesses the pulse at a time before it searches.
    guess: (f64, f64),
}

impl PulseTrain {
    /// A train; pulses are sorted by start. Errors on a width ≤ 0, a negative or
    /// non-finite amplitude, or overlapping pulses.
    pub fn new(shape: PulseShape, width: f64, pulses: Vec<Pulse>) -> Result<PulseTrain> {
        let widths = vec![width; pulses.len()];
        PulseTrain::with_widths(shape, width, pulses, widths)
    }

    /// A train whose pulse `i` lasts `widths[i]` (each > 0); `width` is the nominal width.
    /// Errors as [`PulseTrain::new`], and when the two lists differ in length.
    pub fn with_widths(
        shape: PulseShape,
        width: f64,
        pulses: Vec<Pulse>,
        widths: Vec<f64>,
    ) -> Result<PulseTrain> {
        if !(width.is_finite() && width > 0.0) {
            return Err(Error::range("pulse", "width", width, "must be > 0"));
        }
        if widths.len() != pulses.len() {
            return Err(Error::Invalid {
                source_name: "pulse train".into(),
                message: format!("{} widths for {} pulses", widths.len(), pulses.len()),
            });
        }
        if let Some(w) = widths.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return Err(Error::range("pulse", "width", *w, "must be > 0"));
        }
        for p in &pulses {
            if !(p.amplitude.is_finite() && p.amplitude >= 0.0) {
                return Err(Error::range(
                    "pulse",
                    "amplitude",
                    p.amplitude,
                    "must be >= 0",
                ));
            }
            if !p.start.is_finite() {
                return Err(Error::range("pulse", "start", p.start, "must be finite"));
            }
        }
        let mut order: Vec<usize> = (0..pulses.len()).collect();
        order.sort_by(|&a, &b| pulses[a].start.total_cmp(&pulses[b].start));
        let pulses: Vec<Pulse> = order.iter().map(|&i| pulses[i]).collect();
        let widths: Vec<f64> = order.iter().map(|&i| widths[i]).collect();
        for (i, w) in pulses.windows(2).enumerate() {
            let ext = shape.extent(widths[i]);
            if w[1].start < w[0].start + ext {
                return Err(Error::Invalid {
                    source_name: "pulse train".into(),
                    message: format!(
                        "pulses at {:.4e} s and {:.4e} s overlap (the first spans {:.4e} s)",
                        w[0].start, w[1].start, ext
                    ),
                });
            }
        }
        let guess = match (pulses.first(), pulses.last()) {
            (Some(a), Some(b)) if b.start > a.start => {
                (a.start, (pulses.len() - 1) as f64 / (b.start - a.start))
            }
            (Some(a), _) => (a.start, 0.0),
            _ => (0.0, 0.0),
        };
        Ok(PulseTrain {
            shape,
            width,
            pulses,
            widths,
            guess,
        })
    }

    /// Time-multiplexed samples: pulse `j` starts at `t0 + j·period` with amplitude
    /// `amplitudes[j]`. Errors unless 0 < width and the pulse fits in the period.
    pub fn multiplexed(
        shape: PulseShape,
        width: f64,
        period: f64,
        t0: f64,
        amplitudes: &[f64],
    ) -> Result<PulseTrain> {
        check_slot(shape, width, period)?;
        let pulses = amplitudes
            .iter()
            .enumerate()
            .map(|(j, &a)| Pulse {
                start: t0 + j as f64 * period,
                amplitude: a,
            })
            .collect();
        PulseTrain::new(shape, width, pulses)
    }

    /// The pulses, sorted by start.
    pub fn pulses(&self) -> &[Pulse] {
        &self.pulses
    }

    /// Pulse shape.
    pub fn shape(&self) -> PulseShape {
        self.shape
    }

    /// Nominal pulse width (FWHM for Gaussians), s.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Width of each pulse, in the order of [`PulseTrain::pulses`], s.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Index of the last pulse starting at or before `t`. The starts strictly increase, so
    /// a guess `k` with `start[k] ≤ t < start[k + 1]` is the answer. For multiplexed samples
    /// (even spacing) the guess from the mean spacing is right almost always, which spares
    /// the array's driver a binary search at every pulse edge; otherwise it searches.
    #[inline]
    fn index_at(&self, t: f64) -> Option<usize> {
        let (t0, inv_spacing) = self.guess;
        let g = (t - t0) * inv_spacing;
        if g >= 0.0 && !self.pulses.is_empty() {
            let k = (g as usize).min(self.pulses.len() - 1);
            let next_after = self.pulses.get(k + 1).is_none_or(|p| p.start > t);
            if self.pulses[k].start <= t && next_after {
                return Some(k);
            }
        }
        self.pulses.partition_point(|p| p.start <= t).checked_sub(1)
    }

    /// The end of the pulse that started last at or before `t` (−∞ before the first) and
    /// the start of the one after it (+∞ after the last).
    #[inline]
    fn pulse_span(&self, t: f64) -> (f64, f64) {
        let (end, next) = match self.index_at(t) {
            Some(i) => (
                self.pulses[i].start + self.shape.extent(self.widths[i]),
                self.pulses.get(i + 1),
            ),
            None => (f64::NEG_INFINITY, self.pulses.first()),
        };
        (end, next.map_or(f64::INFINITY, |p| p.start))
    }
}

/// Checks that a pulse of `width` fits in a multiplexing `period`.
pub fn check_slot(shape: PulseShape, width: f64, period: f64) -> Result<()> {
    if !(width.is_finite() && width > 0.0) {
        return Err(Error::range("pulse", "width", width, "must be > 0"));
    }
    if !(period.is_finite() && period > shape.extent(width)) {
        let allowed = format!("must be > the pulse's extent ({:e} s)", shape.extent(width));
        return Err(Error::range("pulse", "period", period, &allowed));
    }
    Ok(())
}

impl Drive for PulseTrain {
    #[inline]
    fn s_ext(&self, t: f64) -> f64 {
        match self.index_at(t) {
            Some(i) => {
                let p = &self.pulses[i];
                p.amplitude * self.shape.envelope(t - p.start, self.widths[i])
            }
            None => 0.0,
        }
    }

    #[inline]
    fn next_break(&self, t: f64) -> f64 {
        match self.pulse_span(t) {
            (end, _) if end > t => end,
            (_, next) => next,
        }
    }

    #[inline]
    fn quiet_until(&self, t: f64) -> f64 {
        match self.pulse_span(t) {
            (end, _) if end > t => t,
            (_, next) => next,
        }
    }

    fn piece(&self, t: f64) -> Piece {
        match self.index_at(t) {
            Some(i) if t < self.pulses[i].start + self.shape.extent(self.widths[i]) => {
                Piece::Pulse {
                    shape: self.shape,
                    start: self.pulses[i].start,
                    amplitude: self.pulses[i].amplitude,
                    width: self.widths[i],
                }
            }
            _ => Piece::Constant(0.0),
        }
    }
}

/// An arbitrary sampled waveform, linearly interpolated (used for recorded inputs).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledDrive {
    t0: f64,
    dt: f64,
    values: Vec<f64>,
}

impl SampledDrive {
    /// Samples `values` (photons, ≥ 0) at `t0 + i·dt`; zero outside.
    pub fn new(t0: f64, dt: f64, values: Vec<f64>) -> Result<SampledDrive> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::range("sampled drive", "dt", dt, "must be > 0"));
        }
        if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(Error::range("sampled drive", "value", *v, "must be >= 0"));
        }
        Ok(SampledDrive { t0, dt, values })
    }
}

impl Drive for SampledDrive {
    fn s_ext(&self, t: f64) -> f64 {
        let x = (t - self.t0) / self.dt;
        if x < 0.0 || self.values.is_empty() {
            return 0.0;
        }
        let i = x.floor() as usize;
        if i + 1 >= self.values.len() {
            return if i + 1 == self.values.len() {
                self.values[i]
            } else {
                0.0
            };
        }
        let f = x - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }

    fn next_break(&self, t: f64) -> f64 {
        // Kinks at every sample: steps end on them so the interpolation stays exact.
        let x = ((t - self.t0) / self.dt).floor() + 1.0;
        let n = self.values.len() as f64;
        if x < 0.0 {
            self.t0
        } else if x <= n {
            let b = self.t0 + x * self.dt;
            if b > t {
                b
            } else {
                self.t0 + (x + 1.0) * self.dt
            }
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The guessed index is the binary search's, on even, jittered and irregular trains, at
    /// the starts and ends themselves, between them and outside the train.
    #[test]
    fn index_at_equals_the_binary_search() {
        let even: Vec<f64> = (0..100).map(|j| 1e-9 + j as f64 * 5e-9).collect();
        let jittered: Vec<f64> = even
            .iter()
            .enumerate()
            .map(|(j, &t)| t + 1e-12 * (((j * 7919) % 13) as f64 - 6.0))
            .collect();
        let irregular = vec![0.0, 1e-10, 3e-9, 3.2e-9, 40e-9, 41e-9];
        for starts in [even, jittered, irregular, vec![2e-9], vec![]] {
            let pulses = starts
                .iter()
                .map(|&start| Pulse {
                    start,
                    amplitude: 1.0,
                })
                .collect();
            let train = PulseTrain::new(PulseShape::Rectangular, 5e-11, pulses).unwrap();
            let mut times = vec![-1.0, -1e-9, 0.0, 1e9, f64::INFINITY, f64::NAN];
            for &s in &starts {
                times.extend([s, s - 1e-18, s + 1e-18, s + 2.5e-11, s + 5e-11, s + 1e-9]);
                times.extend([s.next_down(), s.next_up()]);
            }
            for t in times {
                let want = train
                    .pulses
                    .partition_point(|p| p.start <= t)
                    .checked_sub(1);
                assert_eq!(train.index_at(t), want, "t = {t:e}, starts {starts:?}");
            }
        }
    }

    #[test]
    fn rectangular_train_values_and_breaks() {
        let tr =
            PulseTrain::multiplexed(PulseShape::Rectangular, 1.0, 5.0, 0.0, &[2.0, 3.0]).unwrap();
        assert_eq!(tr.s_ext(-0.1), 0.0);
        assert_eq!(tr.s_ext(0.0), 2.0);
        assert_eq!(tr.s_ext(0.99), 2.0);
        assert_eq!(tr.s_ext(1.0), 0.0);
        assert_eq!(tr.s_ext(5.5), 3.0);
        assert_eq!(tr.next_break(-1.0), 0.0);
        assert_eq!(tr.next_break(0.0), 1.0);
        assert_eq!(tr.next_break(1.0), 5.0);
        assert_eq!(tr.next_break(6.0), f64::INFINITY);
    }

    #[test]
    fn per_pulse_widths_move_the_trailing_edges() {
        let p = |start| Pulse {
            start,
            amplitude: 2.0,
        };
        // Given out of order: widths follow their pulses through the sort.
        let tr = PulseTrain::with_widths(
            PulseShape::Rectangular,
            1.0,
            vec![p(5.0), p(0.0)],
            vec![0.5, 1.5],
        )
        .unwrap();
        assert_eq!(tr.widths(), &[1.5, 0.5]);
        assert_eq!(tr.s_ext(1.4), 2.0);
        assert_eq!(tr.s_ext(1.5), 0.0);
        assert_eq!(tr.s_ext(5.4), 2.0);
        assert_eq!(tr.s_ext(5.5), 0.0);
        assert_eq!(tr.next_break(0.0), 1.5);
        assert_eq!(tr.next_break(5.0), 5.5);
        assert!(
            PulseTrain::with_widths(PulseShape::Rectangular, 1.0, vec![p(0.0)], vec![0.0]).is_err()
        );
        assert!(
            PulseTrain::with_widths(PulseShape::Rectangular, 1.0, vec![p(0.0)], vec![]).is_err()
        );
    }

    #[test]
    fn a_piece_gives_the_drives_values_up_to_its_break() {
        for shape in [PulseShape::Rectangular, PulseShape::Gaussian] {
            let tr = PulseTrain::with_widths(
                shape,
                1.0,
                vec![
                    Pulse {
                        start: 0.0,
                        amplitude: 2.0,
                    },
                    Pulse {
                        start: 5.0,
                        amplitude: 3.0,
                    },
                ],
                vec![1.0, 0.5],
            )
            .unwrap();
            // Piece starts on both sides of every edge, and inside pulses and gaps.
            for t in [-2.0, 0.0, 0.3, 1.0, 2.9, 3.0, 4.0, 5.0, 5.2, 5.5, 6.5, 9.0] {
                let piece = tr.piece(t);
                let end = tr.next_break(t).min(t + 20.0);
                for k in 0..64 {
                    let u = t + (end - t) * f64::from(k) / 64.0;
                    assert_eq!(piece.s_ext(&tr, u), tr.s_ext(u), "{shape:?} t {t} u {u}");
                }
            }
        }
        assert_eq!(NoDrive.piece(1.0).s_ext(&NoDrive, 7.0), 0.0);
        let sampled = SampledDrive::new(0.0, 1.0, vec![1.0, 3.0]).unwrap();
        assert_eq!(sampled.piece(0.0), Piece::Other);
        assert_eq!(sampled.piece(0.0).s_ext(&sampled, 0.5), 2.0);
    }

    #[test]
    fn gaussian_peaks_at_centre_with_fwhm() {
        let s = PulseShape::Gaussian;
        assert!((s.envelope(1.5, 1.0) - 1.0).abs() < 1e-12);
        assert!((s.envelope(1.0, 1.0) - 0.5).abs() < 1e-12);
        assert!((s.envelope(2.0, 1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn width_must_fit_period() {
        let e = PulseTrain::multiplexed(PulseShape::Rectangular, 5e-9, 5e-9, 0.0, &[1.0]);
        assert!(e.unwrap_err().to_string().contains("period"));
        assert!(PulseTrain::multiplexed(PulseShape::Rectangular, -1.0, 5.0, 0.0, &[1.0]).is_err());
        assert!(PulseTrain::multiplexed(PulseShape::Rectangular, 1.0, 5.0, 0.0, &[-1.0]).is_err());
    }
}
