use dfbsa::sim::{RunOptions, simulate};
use dfbsa::{Bias, DeviceParams, PulseShape, PulseTrain, Yamada};
fn main() {
    let m = Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(0.95)).unwrap();
    for amp in [0.5, 1.01] {
        let train = PulseTrain::multiplexed(
            PulseShape::Rectangular,
            100e-12,
            10e-9,
            0.0,
            &[amp * 8784.7],
        )
        .unwrap();
        let opts = RunOptions::default();
        let mut hist = [0u32; 50];
        let mut last = (0.0, 0.0, 0.0, 0.0);
        let r = simulate(&m, m.rest_state(), 0.0, 10e-9, &train, &opts, None, |st| {
            let b = ((st.t * 1e11) as usize).min(49);
            hist[b] += 1;
            if b == 5 {
                last = (st.t - st.t0, st.y.s, st.y.n1, st.y.n2);
            }
        })
        .unwrap();
        println!(
            "u={amp} {:?} spikes {} per 10ps: {:?}",
            r.stats,
            r.spikes.len(),
            hist
        );
        println!(
            "  at 50-60ps: h={:e} s={:e} n1={:e} n2={:e}",
            last.0, last.1, last.2, last.3
        );
        let rest = m.rest_state();
        println!("  rest {:?}", rest);
    }
}
