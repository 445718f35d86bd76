//! Many lasers integrated at once, one per SIMD lane.
//!
//! Every laser of an array obeys the same equations, so [`simulate_lanes`] runs up to
//! [`LANES`] of them side by side: each lane keeps its own time, step size, drive piece,
//! segment and noise stream and takes exactly the steps [`crate::integrate::Integrator`]
//! would take for it alone (same step-size control, quiet skips, rejections and noise
//! draws), but the arithmetic of an attempted step (the four stages' coefficients, the three
//! `e^z − 1`, the error norm) is done for all lanes in one loop that the compiler vectorises (AVX-512 or
//! AVX2, picked at run time). So is the bookkeeping of ordinary steps (accept or reject,
//! the next step size, the detector, the quiet test: `complete_all`); the driver's scalar
//! code only sees a lane at a pulse edge, a segment end, a quiet stretch, a spike's end or
//! on every step of a noisy run. A lane whose run ends takes the next one from the queue.
//!
//! The one difference to the one-laser integrator is `e^z − 1`: here it is
//! `expm1::exp_m1` (a series that vectorises, within a few ulp of the C library's),
//! so results agree with [`crate::sim::simulate_piecewise`] to rounding, not to the bit
//! (tested in `tests/lanes.rs`). They do not depend on how runs are grouped into lanes or
//! threads: a lane's arithmetic never looks at another lane.

use crate::detect::{OnlineDetector, Spike};
use crate::drive::{Drive, Piece, PulseShape};
use crate::error::{Error, Result};
use crate::expm1::exp_m1;
use crate::integrate::{Stats, StepInfo, Tolerances, etdrk4, grow, rejects, shrink, step_margin};
use crate::model::{CoeffConsts, Coeffs, State, Yamada};
use crate::noise::Langevin;
use crate::quiet::Linear;
use crate::sim::{Record, RunOptions, RunResult, check_span};

/// Lanes per group: eight f64 lanes fill one AVX-512 register (two AVX2 ones). Sixteen ran
/// the clean standard workload 1.07x faster on AVX2 but 0.85-0.90x as fast on AVX-512, and
/// the closed loop's noisy single-slot runs slower on both
/// (`docs/results/speed/laser-step-control-2026-12-25.md`).
pub const LANES: usize = 8;

/// One run for [`simulate_lanes`]: the arguments of [`crate::sim::simulate_piecewise`].
pub struct Job<'a, D: Drive + ?Sized> {
    /// `(start, model)` per segment, starts increasing.
    pub segments: &'a [(f64, Yamada)],
    /// State at the first segment's start.
    pub y0: State,
    /// End of the run, s.
    pub t1: f64,
    /// The drive.
    pub drive: &'a D,
    /// Spontaneous-emission noise, if any.
    pub noise: Option<&'a mut Langevin>,
}

/// Runs every job as [`crate::sim::simulate_piecewise`] would (spikes, end state and
/// statistics; no traces: `opts.record` must be [`Record::None`]), [`LANES`] at a time.
/// `on_step(job, step)` sees every accepted step of every job, each job's in time order.
pub fn simulate_lanes<D: Drive + ?Sized>(
    jobs: Vec<Job<'_, D>>,
    opts: &RunOptions,
    mut on_step: impl FnMut(usize, &StepInfo),
) -> Result<Vec<RunResult>> {
    if opts.record != Record::None {
        return Err(Error::Invalid {
            source_name: "simulation".into(),
            message: "runs on lanes record no trace; use sim::simulate_piecewise".into(),
        });
    }
    for job in &jobs {
        let t0 = job.segments.first().map_or(job.t1, |s| s.0);
        check_span(t0, job.t1)?;
    }
    let (kernel, kernel_math) = pick_kernel();
    let n = jobs.len();
    let mut results: Vec<Option<RunResult>> = (0..n).map(|_| None).collect();
    // A run without segments integrates nothing (as in simulate_piecewise).
    let mut pending = Vec::with_capacity(n);
    for (i, job) in jobs.into_iter().enumerate() {
        if job.segments.is_empty() {
            results[i] = Some(RunResult {
                end: job.y0,
                ..RunResult::default()
            });
        } else {
            pending.push((i, job));
        }
    }
    let mut queue = pending.into_iter();
    let mut lanes: [Option<Lane<'_, D>>; LANES] = Default::default();
    let mut batch = Batch::default();
    for (l, slot) in lanes.iter_mut().enumerate() {
        advance(
            slot,
            l,
            &mut queue,
            &mut results,
            &mut batch,
            opts,
            &mut on_step,
        )?;
    }
    // Lanes without a run stay idle (the kernel leaves them alone) until the end.
    for (l, slot) in lanes.iter().enumerate() {
        if slot.is_none() {
            batch.idle(l);
        }
    }
    let mut running = lanes.iter().filter(|s| s.is_some()).count();
    while running > 0 {
        if !batch.fast.iter().any(|&f| f != 0) {
            // No fast lane (noisy runs, Gaussian pulses): the driver completes every step.
            kernel_math(&mut batch, &opts.tol);
            for (l, slot) in lanes.iter_mut().enumerate() {
                if let Some(lane) = slot.as_mut() {
                    lane.complete(&batch, l, &mut on_step)?;
                    advance(
                        slot,
                        l,
                        &mut queue,
                        &mut results,
                        &mut batch,
                        opts,
                        &mut on_step,
                    )?;
                    if slot.is_none() {
                        batch.idle(l);
                        running -= 1;
                    }
                }
            }
            continue;
        }
        let events = kernel(&mut batch, &opts.tol);
        // Steps the kernel completed itself, shown in the order they were taken.
        for l in 0..LANES {
            if batch.accepted[l] != 0 {
                on_step(batch.job[l], &batch.accepted_step(l));
            }
        }
        // Most calls leave nothing to the driver.
        if events == EVENT_NONE {
            continue;
        }
        for (l, slot) in lanes.iter_mut().enumerate() {
            if batch.event[l] == EVENT_NONE {
                continue;
            }
            if let Some(lane) = slot.as_mut() {
                if batch.fast[l] != 0 {
                    lane.pull(&batch, l);
                }
                match batch.event[l] {
                    EVENT_COMPLETE => lane.complete(&batch, l, &mut on_step)?,
                    _ if batch.emitted[l] != 0 => lane.spikes.push(Spike {
                        time: lane.detector.peak_t,
                        peak: lane.detector.peak,
                    }),
                    _ => {}
                }
                advance(
                    slot,
                    l,
                    &mut queue,
                    &mut results,
                    &mut batch,
                    opts,
                    &mut on_step,
                )?;
                if slot.is_none() {
                    batch.idle(l);
                    running -= 1;
                }
            }
        }
    }
    Ok(results
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect())
}

/// Brings lane `l` to its next attempted step and loads it into the batch; a lane whose
/// run is over hands in its result and takes the next job, or stays empty.
// This and the lane's per-step methods are forced inline into the lane loop: they ran on
// every step before `complete_all` took ordinary steps over, and inlined ran 1.2x faster
// (measured with `photonav bench`'s laser workload, same results to the bit).
#[inline(always)]
fn advance<'a, D: Drive + ?Sized>(
    slot: &mut Option<Lane<'a, D>>,
    l: usize,
    queue: &mut impl Iterator<Item = (usize, Job<'a, D>)>,
    results: &mut [Option<RunResult>],
    batch: &mut Batch,
    opts: &RunOptions,
    on_step: &mut impl FnMut(usize, &StepInfo),
) -> Result<()> {
    loop {
        if slot.is_none() {
            match queue.next() {
                Some((i, job)) => *slot = Some(Lane::start(i, job, opts)),
                None => return Ok(()),
            }
        }
        let lane = slot.as_mut().expect("filled above");
        if lane.prepare(&opts.tol, on_step)? {
            lane.load(batch, l, &opts.tol);
            return Ok(());
        }
        let done = slot.take().expect("filled above");
        let index = done.index;
        results[index] = Some(done.finish());
    }
}

/// One lane's run: the state [`crate::integrate::Integrator::run`] keeps for one laser,
/// plus where it is in its segments.
struct Lane<'a, D: Drive + ?Sized> {
    index: usize,
    job: Job<'a, D>,
    /// Index of the current segment (`segments.len()` once past the last).
    seg: usize,
    seg_end: f64,
    model: Yamada,
    consts: CoeffConsts,
    linear: Option<(Yamada, Option<Linear>)>,
    h_max: f64,
    y: State,
    t: f64,
    /// Step size carried between steps and segments.
    h: f64,
    brk: f64,
    piece: Piece,
    quiet_to: f64,
    stats: Stats,
    detector: OnlineDetector,
    spikes: Vec<Spike>,
    /// The step being attempted: its size, whether it ends at `limit`, and `limit`.
    step: (f64, bool, f64),
}

impl<'a, D: Drive + ?Sized> Lane<'a, D> {
    fn start(index: usize, job: Job<'a, D>, opts: &RunOptions) -> Lane<'a, D> {
        // Jobs without segments never reach a lane (see simulate_lanes).
        let model = job.segments[0].1;
        let mut lane = Lane {
            index,
            y: job.y0,
            job,
            seg: 0,
            seg_end: f64::NEG_INFINITY,
            model,
            consts: model.coeff_consts(),
            linear: None,
            h_max: opts.tol.h_max,
            t: 0.0,
            h: 1e-12,
            brk: f64::INFINITY,
            piece: Piece::Other,
            quiet_to: f64::NEG_INFINITY,
            stats: Stats::default(),
            detector: OnlineDetector::new(opts.detector),
            spikes: Vec::new(),
            step: (0.0, false, 0.0),
        };
        lane.begin_segment(&opts.tol);
        lane
    }

    /// Enters segment `self.seg` or the first non-empty one after it; false past the last.
    fn begin_segment(&mut self, tol: &Tolerances) -> bool {
        let segs = self.job.segments;
        while let Some(&(start, model)) = segs.get(self.seg) {
            let end = segs
                .get(self.seg + 1)
                .map_or(self.job.t1, |s| s.0)
                .min(self.job.t1);
            if end <= start {
                self.seg += 1;
                continue;
            }
            self.model = model;
            self.consts = model.coeff_consts();
            self.seg_end = end;
            self.h_max = match self.job.noise.as_deref() {
                Some(n) => tol.h_max.min(n.h_max()),
                None => tol.h_max,
            };
            if tol.quiet.is_some() && !matches!(&self.linear, Some((m, _)) if *m == model) {
                self.linear = Some((model, Linear::new(&model)));
            }
            self.t = start;
            self.brk = self.job.drive.next_break(start);
            self.piece = self.job.drive.piece(start);
            self.quiet_to = self.job.drive.quiet_until(start);
            return true;
        }
        false
    }

    #[inline(always)]
    fn observe(&mut self, info: &StepInfo, on_step: &mut impl FnMut(usize, &StepInfo)) {
        if let Some(s) = self.detector.push(info.t, info.y.s, info.s_ext) {
            self.spikes.push(s);
        }
        on_step(self.index, info);
    }

    /// Advances through segment ends and quiet stretches to the next attempted step;
    /// true when there is one, false when the run is over.
    #[inline(always)]
    fn prepare(
        &mut self,
        tol: &Tolerances,
        on_step: &mut impl FnMut(usize, &StepInfo),
    ) -> Result<bool> {
        loop {
            if self.seg >= self.job.segments.len() {
                return Ok(false);
            }
            if self.t >= self.seg_end {
                if !self.y.is_physical() {
                    return Err(Error::Integration(format!(
                        "state became unphysical: {:?}",
                        self.y
                    )));
                }
                self.seg += 1;
                if !self.begin_segment(tol) {
                    return Ok(false);
                }
                continue;
            }
            let drive = self.job.drive;
            while self.brk <= self.t {
                self.brk = drive.next_break(self.t);
                self.piece = drive.piece(self.t);
                self.quiet_to = drive.quiet_until(self.t);
            }
            let limit = self.seg_end.min(self.brk);
            if let (Some(q), Some((_, Some(lin)))) = (&tol.quiet, &self.linear)
                && self.quiet_to >= limit
                && limit - self.t > 2.0 * self.h
                && (lin.is_quiet(&self.y, q)
                    || q.settle_at_end.is_some_and(|m| {
                        limit >= self.seg_end && lin.is_settling(&self.model, &self.y, q, m)
                    }))
            {
                let y0 = self.y;
                lin.advance(&mut self.y, limit - self.t, self.job.noise.as_deref_mut());
                self.stats.skipped += 1;
                let info = StepInfo::new(
                    (self.t, limit),
                    (y0, self.y),
                    0.0,
                    true,
                    self.model.coeffs(&y0, 0.0),
                );
                self.t = limit;
                self.observe(&info, on_step);
                continue;
            }
            let mut h = self.h.min(self.h_max);
            let mut hits_limit = false;
            if limit - (self.t + h) < 1e-17 {
                h = limit - self.t;
                hits_limit = true;
            }
            self.step = (h, hits_limit, limit);
            return Ok(true);
        }
    }

    /// Puts the attempted step's inputs into lane `l` of the batch, with everything the
    /// kernel needs to complete ordinary steps of this lane itself (see [`Batch`]).
    #[inline(always)]
    fn load(&self, b: &mut Batch, l: usize, tol: &Tolerances) {
        let (h, hits_limit, limit) = self.step;
        let drive = self.job.drive;
        b.n1[l] = self.y.n1;
        b.n2[l] = self.y.n2;
        b.s[l] = self.y.s;
        b.h[l] = h;
        b.s0[l] = self.piece.s_ext(drive, self.t);
        b.sm[l] = self.piece.s_ext(drive, self.t + 0.5 * h);
        b.se[l] = self.piece.s_ext(drive, self.t + h * (1.0 - 1e-9));
        if b.loaded[l] != Some((self.index, self.seg)) {
            b.set_consts(l, &self.consts);
            b.loaded[l] = Some((self.index, self.seg));
        }
        // The kernel evaluates S_ext as `base`, or `amp` inside [start, start + width):
        // that is every piece of a rectangular train; other pieces and noisy runs take
        // every step here, and the rest of the lane's state stays in the lane.
        let piece = match self.piece {
            Piece::Constant(v) => Some((0.0, 0.0, v, v)),
            Piece::Pulse {
                shape: PulseShape::Rectangular,
                start,
                amplitude,
                width,
            } => Some((start, width, amplitude, 0.0)),
            _ => None,
        };
        let Some((start, width, amp, base)) = piece.filter(|_| self.job.noise.is_none()) else {
            b.fast[l] = 0;
            return;
        };
        b.fast[l] = 1;
        b.job[l] = self.index;
        b.t[l] = self.t;
        b.hc[l] = self.h;
        b.hits[l] = hits_limit as u64;
        b.limit[l] = limit;
        b.seg_end[l] = self.seg_end;
        b.brk[l] = self.brk;
        b.quiet_to[l] = self.quiet_to;
        b.h_max[l] = self.h_max;
        b.p_start[l] = start;
        b.p_width[l] = width;
        b.p_amp[l] = amp;
        b.p_base[l] = base;
        // The quiet and settling tests of `prepare`, with their bounds computed as there.
        b.q_on[l] = 0;
        b.settle_on[l] = 0;
        if let (Some(q), Some((_, Some(lin)))) = (&tol.quiet, &self.linear) {
            b.q_on[l] = 1;
            b.r_n1[l] = lin.rest.n1;
            b.r_n2[l] = lin.rest.n2;
            b.r_s[l] = lin.rest.s;
            b.q_n1[l] = q.carriers * lin.unit[0];
            b.q_n2[l] = q.carriers * lin.unit[1];
            b.q_s[l] = q.photons * lin.unit[2];
            if let Some(m) = q.settle_at_end {
                b.settle_on[l] = 1;
                b.settle_s[l] = (1.0 + q.photons) * lin.rest.s / (1.0 - m);
                b.settle_g[l] = (1.0 - m) * self.model.net_gain(lin.rest.n1, lin.rest.n2);
            }
        }
        let d = &self.detector;
        b.d_in[l] = d.in_spike as u64;
        b.d_prev[l] = d.prev_s;
        b.d_peak[l] = d.peak;
        b.d_peak_t[l] = d.peak_t;
        b.d_thr[l] = d.det.threshold;
        b.d_rel[l] = d.det.threshold * d.det.release;
        b.steps[l] = self.stats.steps;
        b.rejected[l] = self.stats.rejected;
    }

    /// Takes back what the kernel advanced in lane `l` (see [`Lane::load`]; only for a lane
    /// loaded as fast).
    #[inline(always)]
    fn pull(&mut self, b: &Batch, l: usize) {
        self.y = State {
            n1: b.n1[l],
            n2: b.n2[l],
            s: b.s[l],
        };
        self.t = b.t[l];
        self.h = b.hc[l];
        self.step = (b.h[l], b.hits[l] != 0, b.limit[l]);
        let d = &mut self.detector;
        d.in_spike = b.d_in[l] != 0;
        d.prev_s = b.d_prev[l];
        d.peak = b.d_peak[l];
        d.peak_t = b.d_peak_t[l];
        self.stats.steps = b.steps[l];
        self.stats.rejected = b.rejected[l];
    }

    /// Accepts or rejects the attempted step from the batch's lane `l`.
    #[inline(always)]
    fn complete(
        &mut self,
        b: &Batch,
        l: usize,
        on_step: &mut impl FnMut(usize, &StepInfo),
    ) -> Result<()> {
        let (h, hits_limit, limit) = self.step;
        if rejects(b.margin[l]) {
            self.stats.rejected += 1;
            self.h = h * b.shrink[l];
            if self.h < 1e-20 {
                return Err(Error::Integration(format!(
                    "integrator step size collapsed at t = {:e} s (state {:?})",
                    self.t, self.y
                )));
            }
            return Ok(());
        }
        self.stats.steps += 1;
        let t = self.t;
        let t_new = if hits_limit { limit } else { t + h };
        let mut y_new = State {
            n1: b.hi_n1[l],
            n2: b.hi_n2[l],
            s: b.hi_s[l],
        };
        if let Some(n) = self.job.noise.as_deref_mut() {
            n.kick(&self.model, &mut y_new, h);
        }
        let drive = self.job.drive;
        let s_end = if hits_limit && limit == self.brk {
            self.piece.s_ext(drive, t + h * (1.0 - 1e-9))
        } else {
            self.piece.s_ext(drive, t_new)
        };
        let cm = Coeffs {
            a: [b.am[0][l], b.am[1][l], b.am[2][l]],
            b: [b.bm[0][l], b.bm[1][l], b.bm[2][l]],
        };
        let info = StepInfo::new((t, t_new), (self.y, y_new), s_end, false, cm);
        self.y = y_new;
        self.t = t_new;
        self.observe(&info, on_step);
        let grow = b.grow[l];
        if !hits_limit || h * grow > self.h {
            self.h = (h * grow).min(self.h_max);
        }
        Ok(())
    }

    fn finish(mut self) -> RunResult {
        if let Some(s) = self.detector.finish() {
            self.spikes.push(s);
        }
        RunResult {
            spikes: self.spikes,
            trace: None,
            end: self.y,
            stats: self.stats,
        }
    }
}

type Lanes = [f64; LANES];
/// Per-lane flags, 0 or 1: 64 bits wide like the numbers, so that loops over them vectorise.
type Flags = [u64; LANES];

/// What the driver must do for a lane after a kernel call (in [`Batch::event`]): nothing
/// (the kernel completed or rejected the step and loaded the next one); complete the step
/// and prepare the next; or only prepare the next (a break, a segment end, a quiet
/// stretch or a spike's end is due).
const EVENT_NONE: u64 = 0;
const EVENT_COMPLETE: u64 = 1;
const EVENT_PREPARE: u64 = 2;

/// One attempted step of every lane, structure of arrays: inputs, then outputs.
///
/// Most steps are ordinary: accepted or rejected inside a drive piece, not ending on it,
/// noiseless. The kernel completes those itself, in the same operations as
/// [`Lane::complete`] and [`Lane::prepare`] (the lane's time, step size, state, detector and
/// counters live here meanwhile, from [`Lane::load`] to [`Lane::pull`]), and hands the
/// driver only the others: the scalar bookkeeping per step was about half the run time.
#[derive(Default)]
struct Batch {
    n1: Lanes,
    n2: Lanes,
    s: Lanes,
    h: Lanes,
    /// S_ext at the step's start, midpoint and end (just inside it).
    s0: Lanes,
    sm: Lanes,
    se: Lanes,
    inv_tau_s: Lanes,
    inv_tau_ph: Lanes,
    c1: Lanes,
    c2: Lanes,
    c1v: Lanes,
    c2v: Lanes,
    ng1: Lanes,
    ng2: Lanes,
    pump: Lanes,
    sp: Lanes,
    /// The midpoint coefficients (a and b of N₁, N₂, S), kept for [`StepInfo::at`].
    am: [Lanes; 3],
    bm: [Lanes; 3],
    hi_n1: Lanes,
    hi_n2: Lanes,
    hi_s: Lanes,
    /// The error margin (`crate::integrate::error_margin`).
    margin: Lanes,
    /// Step-size factors after a rejection and after an accepted step.
    shrink: Lanes,
    grow: Lanes,
    /// Whose constants (job, segment) each lane holds: they change only with the segment.
    loaded: [Option<(usize, usize)>; LANES],
    /// The lane's job.
    job: [usize; LANES],
    /// The kernel may complete this lane's steps (see [`Lane::load`]).
    fast: Flags,
    /// The lane's time, carried step size, and whether the attempted step ends at `limit`.
    t: Lanes,
    hc: Lanes,
    hits: Flags,
    limit: Lanes,
    seg_end: Lanes,
    brk: Lanes,
    quiet_to: Lanes,
    h_max: Lanes,
    /// The drive piece: S_ext is `p_amp` inside [`p_start`, `p_start + p_width`), else `p_base`.
    p_start: Lanes,
    p_width: Lanes,
    p_amp: Lanes,
    p_base: Lanes,
    /// The quiet test: resting state and bounds; the settling test's bounds.
    q_on: Flags,
    r_n1: Lanes,
    r_n2: Lanes,
    r_s: Lanes,
    q_n1: Lanes,
    q_n2: Lanes,
    q_s: Lanes,
    settle_on: Flags,
    settle_s: Lanes,
    settle_g: Lanes,
    /// The detector's state, threshold and release level.
    d_in: Flags,
    d_prev: Lanes,
    d_peak: Lanes,
    d_peak_t: Lanes,
    d_thr: Lanes,
    d_rel: Lanes,
    steps: [u64; LANES],
    rejected: [u64; LANES],
    /// Outputs for the driver: the step the kernel accepted (start, start state, S_ext at
    /// its end), the event, and whether the detector ended a spike.
    accepted: Flags,
    t0: Lanes,
    y0_n1: Lanes,
    y0_n2: Lanes,
    y0_s: Lanes,
    s_end: Lanes,
    event: [u64; LANES],
    emitted: Flags,
}

impl Batch {
    fn set_consts(&mut self, l: usize, c: &CoeffConsts) {
        self.inv_tau_s[l] = c.inv_tau_s;
        self.inv_tau_ph[l] = c.inv_tau_ph;
        self.c1[l] = c.c1;
        self.c2[l] = c.c2;
        self.c1v[l] = c.c1v;
        self.c2v[l] = c.c2v;
        self.ng1[l] = c.ng1;
        self.ng2[l] = c.ng2;
        self.pump[l] = c.pump;
        self.sp[l] = c.sp;
    }

    /// A lane without a run: finite inputs whose results nobody reads.
    fn idle(&mut self, l: usize) {
        self.n1[l] = 1.0;
        self.n2[l] = 1.0;
        self.s[l] = 1.0;
        self.h[l] = 0.0;
        self.s0[l] = 0.0;
        self.sm[l] = 0.0;
        self.se[l] = 0.0;
        self.set_consts(l, &CoeffConsts::default());
        self.loaded[l] = None;
        self.fast[l] = 0;
    }

    /// The step the kernel accepted in lane `l`, for the observer.
    #[inline(always)]
    fn accepted_step(&self, l: usize) -> StepInfo {
        let cm = Coeffs {
            a: [self.am[0][l], self.am[1][l], self.am[2][l]],
            b: [self.bm[0][l], self.bm[1][l], self.bm[2][l]],
        };
        let y0 = State {
            n1: self.y0_n1[l],
            n2: self.y0_n2[l],
            s: self.y0_s[l],
        };
        let y = State {
            n1: self.n1[l],
            n2: self.n2[l],
            s: self.s[l],
        };
        StepInfo::new((self.t0[l], self.t[l]), (y0, y), self.s_end[l], false, cm)
    }
}

/// Whole-batch operations for [`complete_all`]: each is one short loop over the lanes,
/// which the compiler turns into one or two vector instructions (written as one loop with
/// the per-lane logic, the same work stayed scalar). Masks are all ones or zero per lane.
mod v {
    use super::{LANES, Lanes};

    pub(super) type Mask = [u64; LANES];

    macro_rules! lanewise {
        ($name:ident, $t:ty, |$($x:ident: $xt:ty),*| $body:expr) => {
            #[inline(always)]
            pub(super) fn $name($($x: $xt),*) -> $t {
                let mut out = [Default::default(); LANES];
                for l in 0..LANES {
                    out[l] = {
                        $(let $x = $x[l];)*
                        $body
                    };
                }
                out
            }
        };
    }

    #[inline(always)]
    fn m(c: bool) -> u64 {
        if c { u64::MAX } else { 0 }
    }

    lanewise!(lt, Mask, |a: Lanes, b: Lanes| m(a < b));
    lanewise!(le, Mask, |a: Lanes, b: Lanes| m(a <= b));
    lanewise!(nonzero, Mask, |a: [u64; LANES]| m(a != 0));
    lanewise!(and, Mask, |a: Mask, b: Mask| a & b);
    lanewise!(or, Mask, |a: Mask, b: Mask| a | b);
    lanewise!(andnot, Mask, |a: Mask, b: Mask| a & !b);
    lanewise!(not, Mask, |a: Mask| !a);
    lanewise!(select, Lanes, |c: Mask, a: Lanes, b: Lanes| f64::from_bits(
        (a.to_bits() & c) | (b.to_bits() & !c)
    ));
    lanewise!(
        select_u,
        [u64; LANES],
        |c: Mask, a: [u64; LANES], b: [u64; LANES]| (a & c) | (b & !c)
    );
    lanewise!(bit, [u64; LANES], |c: Mask| c & 1);
    lanewise!(add_u, [u64; LANES], |a: [u64; LANES], b: [u64; LANES]| a
        + b);
    lanewise!(add, Lanes, |a: Lanes, b: Lanes| a + b);
    lanewise!(sub, Lanes, |a: Lanes, b: Lanes| a - b);
    lanewise!(mul, Lanes, |a: Lanes, b: Lanes| a * b);

    #[inline(always)]
    pub(super) fn scale(a: Lanes, f: f64) -> Lanes {
        a.map(|x| f * x)
    }
    lanewise!(min, Lanes, |a: Lanes, b: Lanes| a.min(b));
    lanewise!(abs_sub, Lanes, |a: Lanes, b: Lanes| (a - b).abs());
}

/// S_ext at the times `t` in each lane's piece: [`Piece::s_ext`] for the pieces
/// [`Lane::load`] lets the kernel handle (a rectangular pulse gives `amplitude · 1`
/// inside, `amplitude · 0 = 0` outside).
#[inline(always)]
fn piece_s_ext(b: &Batch, t: &Lanes) -> Lanes {
    let dt = v::sub(*t, b.p_start);
    let inside = v::and(v::le([0.0; LANES], dt), v::lt(dt, b.p_width));
    v::select(inside, b.p_amp, b.p_base)
}

/// [`Lane::complete`] and [`Lane::prepare`] for every lane whose step is ordinary, in the
/// same operations; the others are left as they were, flagged for the driver. Returns the
/// OR of the lanes' events (so [`EVENT_NONE`] when the driver has nothing to do).
#[inline(always)]
fn complete_all(b: &mut Batch) -> u64 {
    use v::*;
    let (t, h) = (b.t, b.h);
    // integrate::rejects: margin < 1 or NaN, i.e. not 1 <= margin.
    let reject = not(le([1.0; LANES], b.margin));
    let h_rejected = mul(h, b.shrink);
    // Steps ending on their limit, and step-size collapse, are the driver's.
    let pre = or(
        or(not(nonzero(b.fast)), andnot(nonzero(b.hits), reject)),
        and(reject, lt(h_rejected, [1e-20; LANES])),
    );
    let acc = andnot(not(pre), reject);
    let rej = andnot(reject, pre);
    let t1 = select(acc, add(t, h), t);
    let n1 = select(acc, b.hi_n1, b.n1);
    let n2 = select(acc, b.hi_n2, b.n2);
    let s = select(acc, b.hi_s, b.s);
    let s_end = piece_s_ext(b, &t1);
    // OnlineDetector::push(t1, s, s_end).
    let vv = sub(s, s_end);
    let rising = lt(b.d_prev, s);
    let was_in = nonzero(b.d_in);
    let higher = and(was_in, lt(b.d_peak, vv));
    let starts = and(andnot(le(b.d_thr, vv), was_in), rising);
    let ends = and(was_in, lt(vv, b.d_rel));
    let emitted = and(acc, ends);
    let new_peak = and(acc, or(higher, starts));
    b.d_prev = select(acc, s, b.d_prev);
    b.d_peak = select(new_peak, vv, b.d_peak);
    b.d_peak_t = select(new_peak, t1, b.d_peak_t);
    let now_in = or(andnot(was_in, ends), starts);
    b.d_in = select_u(acc, bit(now_in), b.d_in);
    let hc = select(
        acc,
        min(mul(h, b.grow), b.h_max),
        select(rej, h_rejected, b.hc),
    );
    b.steps = add_u(b.steps, bit(acc));
    b.rejected = add_u(b.rejected, bit(rej));
    // Lane::prepare from its segment and break checks on.
    let limit = b.limit;
    let leaves = or(le(b.seg_end, t1), le(b.brk, t1));
    let near_rest = and(
        and(
            le(abs_sub(n1, b.r_n1), b.q_n1),
            le(abs_sub(n2, b.r_n2), b.q_n2),
        ),
        le(abs_sub(s, b.r_s), b.q_s),
    );
    // Yamada::net_gain.
    let gain = sub(
        add(mul(b.c1, sub(n1, b.ng1)), mul(b.c2, sub(n2, b.ng2))),
        b.inv_tau_ph,
    );
    let settling = and(
        and(nonzero(b.settle_on), le(b.seg_end, limit)),
        and(le(s, b.settle_s), le(gain, b.settle_g)),
    );
    let quiet = and(
        and(nonzero(b.q_on), le(limit, b.quiet_to)),
        and(lt(scale(hc, 2.0), sub(limit, t1)), or(near_rest, settling)),
    );
    let post = or(or(leaves, quiet), emitted);
    let h_capped = min(hc, b.h_max);
    let hits = lt(sub(limit, add(t1, h_capped)), [1e-17; LANES]);
    let h_next = select(hits, sub(limit, t1), h_capped);
    b.t = t1;
    b.hc = hc;
    b.n1 = n1;
    b.n2 = n2;
    b.s = s;
    b.h = select(pre, h, h_next);
    b.hits = select_u(pre, b.hits, bit(hits));
    let s0 = piece_s_ext(b, &t1);
    let sm = piece_s_ext(b, &add(t1, scale(h_next, 0.5)));
    let se = piece_s_ext(b, &add(t1, scale(h_next, 1.0 - 1e-9)));
    b.s0 = select(pre, b.s0, s0);
    b.sm = select(pre, b.sm, sm);
    b.se = select(pre, b.se, se);
    b.accepted = bit(acc);
    b.emitted = bit(emitted);
    b.t0 = t;
    b.s_end = s_end;
    b.event = select_u(
        pre,
        [EVENT_COMPLETE; LANES],
        select_u(post, [EVENT_PREPARE; LANES], [EVENT_NONE; LANES]),
    );
    // From the registers: the driver reading the stored events back right after the
    // kernel's wide stores waited on them (a tenth of the run in `perf`).
    b.event.iter().fold(0, |a, &e| a | e)
}

/// The step of [`crate::integrate`] for every lane ([`etdrk4`] and [`step_margin`], the same
/// operations as on one laser) and its step-size factors.
#[inline(always)]
fn step_all<const COMPLETE: bool>(b: &mut Batch, tol: &Tolerances) -> u64 {
    for l in 0..LANES {
        let y = [b.n1[l], b.n2[l], b.s[l]];
        let k = CoeffConsts {
            inv_tau_s: b.inv_tau_s[l],
            inv_tau_ph: b.inv_tau_ph[l],
            c1: b.c1[l],
            c2: b.c2[l],
            c1v: b.c1v[l],
            c2v: b.c2v[l],
            ng1: b.ng1[l],
            ng2: b.ng2[l],
            pump: b.pump[l],
            sp: b.sp[l],
        };
        let st = etdrk4(&k, y, b.h[l], [b.s0[l], b.sm[l], b.se[l]], exp_m1);
        let margin = step_margin(tol, &k, y, &st);
        b.margin[l] = margin;
        b.shrink[l] = shrink(margin);
        b.grow[l] = grow(margin);
        for i in 0..3 {
            b.am[i][l] = st.mid.a[i];
            b.bm[i][l] = st.mid.b[i];
        }
        b.hi_n1[l] = st.high[0];
        b.hi_n2[l] = st.high[1];
        b.hi_s[l] = st.high[2];
        b.y0_n1[l] = y[0];
        b.y0_n2[l] = y[1];
        b.y0_s[l] = y[2];
    }
    if COMPLETE { complete_all(b) } else { 0 }
}

fn step_plain<const COMPLETE: bool>(b: &mut Batch, tol: &Tolerances) -> u64 {
    step_all::<COMPLETE>(b, tol)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn step_avx512<const COMPLETE: bool>(b: &mut Batch, tol: &Tolerances) -> u64 {
    step_all::<COMPLETE>(b, tol)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn step_avx2<const COMPLETE: bool>(b: &mut Batch, tol: &Tolerances) -> u64 {
    step_all::<COMPLETE>(b, tol)
}

/// A kernel: one attempted step of every lane; with [`complete_all`], returns the OR of the
/// lanes' events (0 without).
type Kernel = fn(&mut Batch, &Tolerances) -> u64;

/// The widest kernel this CPU runs, with and without [`complete_all`] (the second for
/// batches without a fast lane, where the driver completes every step and reads only the
/// step's results). All give the same
/// bits: Rust never contracts a·b + c, and the only fused operations are `exp_m1`'s
/// explicit, exactly rounded `mul_add`s (a library call on the plain kernel, which only
/// CPUs without FMA units use).
fn pick_kernel() -> (Kernel, Kernel) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has AVX-512F and FMA (checked on the line above).
            return (
                |b, t| unsafe { step_avx512::<true>(b, t) },
                |b, t| unsafe { step_avx512::<false>(b, t) },
            );
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has AVX2 and FMA (checked on the line above).
            return (
                |b, t| unsafe { step_avx2::<true>(b, t) },
                |b, t| unsafe { step_avx2::<false>(b, t) },
            );
        }
    }
    (step_plain::<true>, step_plain::<false>)
}
