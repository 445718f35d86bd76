//! Accuracy of the adaptive integrator on the standard workload's drives against classical
//! RK4 at dt = 0.01 ps (the tests' reference), for checking that a change to the
//! integrator does not make it less accurate:
//!
//! ```text
//! cargo run --release -p dfbsa --example laser_accuracy [CHANNELS] [SAMPLES]
//! ```
//!
//! Per channel it runs the array's options (quiet skips, settling at the end) and the
//! reference over the same pulse train from rest, and prints spike counts, the largest
//! spike time, peak and FWHM differences, and the largest state differences at the slot
//! starts (N₁ and S relative, N₂ relative to N_g2).

use dfbsa::array::standard_workload;
use dfbsa::detect::{Detector, spikes_in_trace};
use dfbsa::integrate::rk4;
use dfbsa::sim::simulate;
use dfbsa::{ArrayConfig, DeviceParams, LaserArray, PulseTrain, Record, State};

fn main() {
    let arg: Vec<String> = std::env::args().collect();
    let channels: usize = arg.get(1).map_or(6, |s| s.parse().expect("CHANNELS"));
    let samples: usize = arg.get(2).map_or(20, |s| s.parse().expect("SAMPLES"));
    let config = ArrayConfig::default();
    let array = LaserArray::new(&DeviceParams::default(), config).expect("array");
    let inputs = standard_workload(channels, samples, 1.0);
    let ch = &array.channels()[0];
    let model = ch.neuron.model();
    let ng2 = DeviceParams::default().absorber.transparency_density;
    let opts = config.channel_options(Record::None);
    let dt = 0.01e-12;
    let t_end = samples as f64 * config.period;
    let det = Detector::default();
    let (mut steps, mut n_fast, mut n_slow) = (0u64, 0usize, 0usize);
    let (mut dt_max, mut dpeak, mut dfwhm) = (0.0f64, 0.0f64, 0.0f64);
    let (mut e_n1, mut e_n2, mut e_s) = (0.0f64, 0.0f64, 0.0f64);
    let mut dt_sum = 0.0;
    for c in 0..channels {
        let amps: Vec<f64> = inputs.iter().map(|r| ch.k * r[c]).collect();
        let train = PulseTrain::multiplexed(config.shape, config.width, config.period, 0.0, &amps)
            .expect("train");
        // Adaptive: step ends, plus the reference's grid inside steps where S is high (so
        // spike times, peaks and widths are read at the same resolution), and the state
        // at every slot start (steps end on pulse edges).
        let (mut ts, mut vs) = (Vec::new(), Vec::new());
        let mut at_slot: Vec<State> = Vec::new();
        let r = simulate(
            model,
            model.rest_state(),
            0.0,
            t_end,
            &train,
            &opts,
            None,
            |st| {
                if !st.skipped && st.y.s.max(st.y0.s) > 1e5 {
                    let mut i = (st.t0 / dt).floor() as i64 + 1;
                    while (i as f64) * dt < st.t {
                        let t = i as f64 * dt;
                        ts.push(t);
                        vs.push(st.at(t).s - st.s_ext);
                        i += 1;
                    }
                }
                ts.push(st.t);
                vs.push(st.y.s - st.s_ext);
                let k = (st.t / config.period).round();
                if (st.t - k * config.period).abs() < 1e-16 && k as usize > at_slot.len() {
                    at_slot.push(st.y);
                }
            },
        )
        .expect("run");
        steps += r.stats.steps;
        let fast = spikes_in_trace(&ts, &vs, &det);
        let mut y = model.rest_state();
        let (mut rt, mut rv) = (Vec::new(), Vec::new());
        let mut ref_slot: Vec<State> = Vec::new();
        let per = (config.period / dt).round() as u64;
        let mut i = 0u64;
        rk4(model, &mut y, 0.0, t_end, dt, &train, |t, y, se| {
            i += 1;
            rt.push(t);
            rv.push(y.s - se);
            if i.is_multiple_of(per) {
                ref_slot.push(*y);
            }
        });
        let slow = spikes_in_trace(&rt, &rv, &det);
        n_fast += fast.len();
        n_slow += slow.len();
        if fast.len() == slow.len() {
            for (f, s) in fast.iter().zip(&slow) {
                dt_max = dt_max.max((f.time - s.time).abs());
                dt_sum += (f.time - s.time).abs();
                dpeak = dpeak.max((f.peak / s.peak - 1.0).abs());
                dfwhm = dfwhm.max((f.fwhm / s.fwhm - 1.0).abs());
            }
        } else {
            println!(
                "channel {c}: {} spikes vs {} in the reference",
                fast.len(),
                slow.len()
            );
        }
        for (a, b) in at_slot.iter().zip(&ref_slot) {
            e_n1 = e_n1.max((a.n1 / b.n1 - 1.0).abs());
            e_n2 = e_n2.max((a.n2 - b.n2).abs() / ng2);
            e_s = e_s.max((a.s / b.s - 1.0).abs());
        }
        assert_eq!(at_slot.len(), ref_slot.len(), "channel {c}: slot starts");
    }
    println!(
        "{channels}x{samples}: {:.1} steps/sample, spikes {n_fast} (ref {n_slow}); spike time max {:.3} ps \
         mean {:.3} ps, peak {:.2e}, fwhm {:.2e}; slot-start states: N1 {:.2e}, N2/Ng2 {:.2e}, S {:.2e}",
        steps as f64 / (channels * samples) as f64,
        dt_max * 1e12,
        dt_sum / n_fast.max(1) as f64 * 1e12,
        dpeak,
        dfwhm,
        e_n1,
        e_n2,
        e_s
    );
}
