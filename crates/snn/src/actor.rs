//! The spiking Actor: `fc1 → LIF → fc2 → LIF → fc3 → mean over T → tanh`.

use crate::encoding::{self, InputEncoding, OBS_DIM, default_input_scale, encode};
use nn::{Dense, Lif, Param, Surrogate, activation};
use rand::{Rng, RngCore};
use rand_distr::{Distribution, StandardNormal};

/// Width of the action.
pub const ACTION_DIM: usize = 2;

/// Everything that defines an Actor besides its weights.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorConfig {
    /// Neurons in the first spiking layer.
    pub h1: usize,
    /// Neurons in the second spiking layer, one laser each (the paper: 128; the default: 256).
    pub h2: usize,
    /// Time steps T per control step.
    pub steps: usize,
    /// Membrane decay β.
    pub beta: f32,
    /// Threshold V_th.
    pub v_th: f32,
    /// Surrogate derivative used in training.
    pub surrogate: Surrogate,
    /// Keep `fc1` and `fc2` weights ≥ 0 (the photonic hardware constraint).
    pub constrained: bool,
    /// Direct (input width 24) or split-signed (26) input.
    pub encoding: InputEncoding,
    /// Fixed per-feature factor applied to the raw observation (24 values).
    pub input_scale: Vec<f32>,
    /// LiDAR sector readings are clamped to at most this many metres before scaling
    /// (`None`: the full range). See [`crate::encoding::scale_row`].
    pub lidar_clip: Option<f32>,
    /// Earlier scans whose sectors the observation carries after its 24 values (0: the
    /// paper's observation). See [`crate::encoding::obs_dim`].
    pub history: usize,
}

impl ActorConfig {
    /// Width of the raw observation this Actor reads: 24, plus 20 per earlier scan.
    pub fn obs_dim(&self) -> usize {
        encoding::obs_dim(self.history)
    }

    /// Width of `fc1`'s input.
    pub fn input_dim(&self) -> usize {
        encoding::input_dim(self.encoding, self.history)
    }
}

impl Default for ActorConfig {
    fn default() -> Self {
        ActorConfig {
            h1: 128,
            h2: 128,
            steps: 1,
            beta: 0.5,
            v_th: 1.0,
            surrogate: Surrogate::ArcTan { slope: 2.0 },
            constrained: true,
            encoding: InputEncoding::Direct,
            input_scale: default_input_scale(),
            lidar_clip: None,
            history: 0,
        }
    }
}

/// Activations of one forward pass, kept for backward. Sequences are `[T, batch, n]`.
#[derive(Clone, Debug, Default)]
struct Cache {
    batch: usize,
    x: Vec<f32>,
    i1: Vec<f32>,
    u1: Vec<f32>,
    s1: Vec<f32>,
    i2: Vec<f32>,
    u2: Vec<f32>,
    s2: Vec<f32>,
    o3: Vec<f32>,
    /// The action before tanh, `[batch, 2]`.
    pre: Vec<f32>,
    action: Vec<f32>,
}

impl Cache {
    fn resize(&mut self, cfg: &ActorConfig, batch: usize) {
        if self.batch == batch && !self.x.is_empty() {
            return;
        }
        let t = cfg.steps;
        self.batch = batch;
        self.x.resize(batch * cfg.input_dim(), 0.0);
        self.i1.resize(batch * cfg.h1, 0.0);
        for v in [&mut self.u1, &mut self.s1] {
            v.resize(t * batch * cfg.h1, 0.0);
        }
        for v in [&mut self.i2, &mut self.u2, &mut self.s2] {
            v.resize(t * batch * cfg.h2, 0.0);
        }
        self.o3.resize(t * batch * ACTION_DIM, 0.0);
        self.pre.resize(batch * ACTION_DIM, 0.0);
        self.action.resize(batch * ACTION_DIM, 0.0);
    }
}

/// Backward scratch buffers.
#[derive(Clone, Debug, Default)]
struct Grads {
    d_o3: Vec<f32>,
    d_s2: Vec<f32>,
    d_i2: Vec<f32>,
    d_s1: Vec<f32>,
    d_i1: Vec<f32>,
}

/// What one control step sends to the laser array, for `photonav act` and co-inference.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorTaps {
    /// The action, in [−1, 1]².
    pub action: [f32; ACTION_DIM],
    /// Layer-2 input currents `fc2(s1)`, `[T, h2]` time-major (exactly `h2` values when T = 1).
    pub layer2_current: Vec<f32>,
    /// Layer-2 spikes (0 or 1), `[T, h2]` time-major.
    pub layer2_spikes: Vec<f32>,
}

/// Extra terms of the Actor loss, each off at 0 (the default: the paper's loss). `preact`
/// keeps tanh out of saturation; `margin` and `rate` are hardware-aware terms for the laser
/// array that replaces layer 2, whose spikes are uncertain only for currents near V_th.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActorPenalties {
    /// λ of `λ · mean(z²)`, `z` the action before tanh (mean over the batch and both
    /// components).
    pub preact: f32,
    /// λ of the margin term `λ · mean(max(0, 1 − |i₂ − V_th| / (w · V_th)))` over every
    /// layer-2 input current `i₂`: a tent that is 1 at the threshold and 0 outside the band,
    /// so its gradient pushes currents inside the band out of it.
    pub margin: f32,
    /// `w`: half-width of that band, relative to V_th (e.g. 0.02).
    pub margin_width: f32,
    /// λ of `λ · max(0, r − r*)²`, `r` the mean layer-2 firing rate, through the surrogate
    /// (a saturated layer 2 makes most lasers fire at every step and carry no information).
    pub rate: f32,
    /// `r*`, the rate above which the rate term acts.
    pub rate_target: f32,
}

impl ActorPenalties {
    /// `d_s2 += ∂(rate term)/∂s₂`, uniform over the spikes.
    fn add_rate_grad(&self, s2: &[f32], d_s2: &mut [f32]) {
        if self.rate == 0.0 || s2.is_empty() {
            return;
        }
        let n = s2.len() as f32;
        let excess = s2.iter().sum::<f32>() / n - self.rate_target;
        if excess > 0.0 {
            let k = 2.0 * self.rate * excess / n;
            d_s2.iter_mut().for_each(|d| *d += k);
        }
    }

    /// `d_i2 += ∂(margin term)/∂i₂`: `∓λ / (N w V_th)` inside the band, 0 outside.
    fn add_margin_grad(&self, i2: &[f32], v_th: f32, d_i2: &mut [f32]) {
        if self.margin == 0.0 || i2.is_empty() {
            return;
        }
        let width = self.margin_width * v_th;
        let k = self.margin / (i2.len() as f32 * width);
        for (d, &i) in d_i2.iter_mut().zip(i2) {
            let x = i - v_th;
            if x.abs() < width {
                // The tent falls away from V_th: descending it moves x away from 0.
                *d -= k * x.signum();
            }
        }
    }
}

/// The spiking Actor (see the crate docs for the exact computation).
#[derive(Clone, Debug)]
pub struct SpikingActor {
    /// Its configuration.
    pub config: ActorConfig,
    /// `Linear(in → h1)`, no bias, `W ≥ 0` when constrained.
    pub fc1: Dense,
    /// `Linear(h1 → h2)`, no bias, `W ≥ 0` when constrained.
    pub fc2: Dense,
    /// `Linear(h2 → 2)`, no bias, signed.
    pub fc3: Dense,
    /// LIF neurons of layer 1 (public so gradient checks can switch to a smooth forward).
    pub lif1: Lif,
    /// LIF neurons of layer 2.
    pub lif2: Lif,
    cache: Cache,
    grads: Grads,
    single: Cache,
}

impl SpikingActor {
    /// A fresh Actor: PyTorch's default `nn.Linear` initialisation, then projected onto
    /// `W ≥ 0` when constrained (as the PyTorch reference does). See
    /// [`SpikingActor::calibrate_firing`] to set the starting firing rate from data.
    pub fn new(config: ActorConfig, rng: &mut impl Rng) -> Self {
        let fc1 = Dense::new(config.input_dim(), config.h1, false, rng);
        let fc2 = Dense::new(config.h1, config.h2, false, rng);
        let fc3 = Dense::new(config.h2, ACTION_DIM, false, rng);
        Self::from_layers(config, fc1, fc2, fc3)
    }

    /// [`SpikingActor::new`] with a ChaCha8 generator seeded by `seed`.
    pub fn with_seed(config: ActorConfig, seed: u64) -> Self {
        use rand::SeedableRng;
        Self::new(config, &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed))
    }

    /// An Actor with the given layers (shapes must agree with `config`).
    ///
    /// # Panics
    /// If a layer's shape or bias disagrees with `config`.
    pub fn from_layers(config: ActorConfig, fc1: Dense, fc2: Dense, fc3: Dense) -> Self {
        assert_eq!(
            config.input_scale.len(),
            OBS_DIM,
            "input_scale must have 24 values"
        );
        assert!(config.steps >= 1, "T must be at least 1");
        let shapes = [
            (&fc1, [config.h1, config.input_dim()]),
            (&fc2, [config.h2, config.h1]),
            (&fc3, [ACTION_DIM, config.h2]),
        ];
        for (layer, shape) in shapes {
            assert_eq!(layer.weight.shape, shape, "Actor layer shape");
            assert!(layer.bias.is_none(), "Actor layers have no bias");
        }
        let lif = Lif::new(config.beta, config.v_th, config.surrogate);
        let mut actor = SpikingActor {
            config,
            fc1,
            fc2,
            fc3,
            lif1: lif,
            lif2: lif,
            cache: Cache::default(),
            grads: Grads::default(),
            single: Cache::default(),
        };
        actor.project();
        actor
    }

    /// Runs `batch` raw observations (`[batch, obs_dim]`, see [`ActorConfig::obs_dim`]) and
    /// returns the actions `[batch, 2]`.
    /// Keeps the activations for [`SpikingActor::backward`].
    pub fn forward(&mut self, obs: &[f32], batch: usize) -> &[f32] {
        let mut cache = std::mem::take(&mut self.cache);
        self.run(obs, batch, &mut cache, None);
        self.cache = cache;
        &self.cache.action
    }

    /// [`SpikingActor::forward`] with a stochastic layer 2, a cheap surrogate of the noisy
    /// laser array: every layer-2 input current is multiplied by `1 + sigma·ξ`, ξ ~ N(0, 1)
    /// from `rng`, before the LIF threshold, as amplitude noise on the pulses injected into
    /// the lasers would (relative σ ≈ 0.2–0.4% makes the array's error rate the paper's; see
    /// docs/results/coinfer.md). A current within a few σ of V_th then fires at random. The
    /// backward treats the factor as 1 (straight through), and the margin term sees the
    /// noisy currents.
    pub fn forward_noisy(
        &mut self,
        obs: &[f32],
        batch: usize,
        sigma: f32,
        rng: &mut impl RngCore,
    ) -> &[f32] {
        let mut cache = std::mem::take(&mut self.cache);
        self.run(obs, batch, &mut cache, Some((sigma, rng)));
        self.cache = cache;
        &self.cache.action
    }

    /// The forward pass; `noise` = (σ, generator) makes layer 2 stochastic.
    fn run(
        &self,
        obs: &[f32],
        batch: usize,
        c: &mut Cache,
        noise: Option<(f32, &mut dyn RngCore)>,
    ) {
        let cfg = &self.config;
        let t = cfg.steps;
        c.resize(cfg, batch);
        encode(
            obs,
            batch,
            &cfg.input_scale,
            cfg.lidar_clip,
            cfg.encoding,
            cfg.history,
            &mut c.x,
        );
        // Direct encoding: the input, and so fc1's current, is the same at every step.
        self.fc1.forward(&c.x, batch, &mut c.i1);
        self.lif1.forward(&c.i1, t, &mut c.s1, &mut c.u1);
        self.fc2.forward(&c.s1, t * batch, &mut c.i2);
        if let Some((sigma, rng)) = noise {
            for i in &mut c.i2 {
                let xi: f32 = StandardNormal.sample(rng);
                *i *= 1.0 + sigma * xi;
            }
        }
        self.lif2.forward(&c.i2, t, &mut c.s2, &mut c.u2);
        self.fc3.forward(&c.s2, t * batch, &mut c.o3);
        // Decode: mean over T, then tanh.
        c.pre.fill(0.0);
        for step in c.o3.chunks_exact(batch * ACTION_DIM) {
            for (z, o) in c.pre.iter_mut().zip(step) {
                *z += o;
            }
        }
        for (a, z) in c.action.iter_mut().zip(&mut c.pre) {
            *z /= t as f32;
            *a = z.tanh();
        }
    }

    /// Backward for the loss gradient `d_action` (`[batch, 2]`) at the actions of the last
    /// [`SpikingActor::forward`]: surrogate BPTT through both LIF layers, adding into the
    /// weight gradients. The gradient is not taken with respect to the observation.
    pub fn backward(&mut self, d_action: &[f32]) {
        self.backward_with(d_action, &ActorPenalties::default());
    }

    /// [`SpikingActor::backward`] for the loss plus the terms of `penalties` (see
    /// [`ActorPenalties`]), evaluated at the activations of the last forward.
    pub fn backward_with(&mut self, d_action: &[f32], penalties: &ActorPenalties) {
        let (c, g) = (&self.cache, &mut self.grads);
        let (b, t) = (c.batch, self.config.steps);
        assert_eq!(
            d_action.len(),
            b * ACTION_DIM,
            "Actor::backward: d_action is not [batch, 2]"
        );
        // tanh, then the mean: every step gets the same gradient, divided by T.
        let mut dz = d_action.to_vec();
        activation::tanh_backward(&c.action, &mut dz);
        if penalties.preact != 0.0 {
            let k = 2.0 * penalties.preact / c.pre.len() as f32;
            for (d, z) in dz.iter_mut().zip(&c.pre) {
                *d += k * z;
            }
        }
        g.d_o3.resize(t * b * ACTION_DIM, 0.0);
        for step in g.d_o3.chunks_exact_mut(b * ACTION_DIM) {
            for (d, z) in step.iter_mut().zip(&dz) {
                *d = z / t as f32;
            }
        }
        g.d_s2.resize(c.s2.len(), 0.0);
        g.d_i2.resize(c.i2.len(), 0.0);
        g.d_s1.resize(c.s1.len(), 0.0);
        g.d_i1.resize(c.i1.len(), 0.0);
        self.fc3.backward(&c.s2, &g.d_o3, t * b, Some(&mut g.d_s2));
        penalties.add_rate_grad(&c.s2, &mut g.d_s2);
        self.lif2.backward(&c.u2, &g.d_s2, t, &mut g.d_i2);
        penalties.add_margin_grad(&c.i2, self.config.v_th, &mut g.d_i2);
        self.fc2.backward(&c.s1, &g.d_i2, t * b, Some(&mut g.d_s1));
        self.lif1.backward(&c.u1, &g.d_s1, t, &mut g.d_i1); // summed over T: current repeated
        self.fc1.backward(&c.x, &g.d_i1, b, None);
    }

    /// The action for one raw observation (no exploration noise).
    pub fn act(&mut self, obs: &[f32]) -> [f32; ACTION_DIM] {
        let mut c = std::mem::take(&mut self.single);
        self.run(obs, 1, &mut c, None);
        let a = [c.action[0], c.action[1]];
        self.single = c;
        a
    }

    /// The action for one raw observation together with the layer-2 currents and spikes.
    pub fn act_with_taps(&mut self, obs: &[f32]) -> ActorTaps {
        let action = self.act(obs);
        ActorTaps {
            action,
            layer2_current: self.single.i2.clone(),
            layer2_spikes: self.single.s2.clone(),
        }
    }

    /// The action with layer 2's spikes produced outside the network (the laser array in
    /// co-inference): software computes the layer-2 currents `u = fc2(s1)`, `layer2` turns
    /// them (`h2` values) into spikes (`h2` values, 0 or 1), software does `fc3` and the
    /// decode. `layer2` is called once per time step; it replaces the LIF of layer 2, so for
    /// T > 1 it sees each step's current with no membrane carried between steps (a laser
    /// relaxes between samples). With T = 1 and `layer2 = |u| u > V_th` this equals
    /// [`SpikingActor::act`]. The taps hold the currents and the spikes `layer2` returned.
    ///
    /// # Panics
    /// If `layer2` returns a vector whose length is not `h2`.
    pub fn act_with_layer2(
        &self,
        obs: &[f32],
        mut layer2: impl FnMut(&[f32]) -> Vec<f32>,
    ) -> ActorTaps {
        let cfg = &self.config;
        let t = cfg.steps;
        let mut x = vec![0.0; cfg.input_dim()];
        encode(
            obs,
            1,
            &cfg.input_scale,
            cfg.lidar_clip,
            cfg.encoding,
            cfg.history,
            &mut x,
        );
        let mut i1 = vec![0.0; cfg.h1];
        self.fc1.forward(&x, 1, &mut i1);
        let (mut s1, mut u1) = (vec![0.0; t * cfg.h1], vec![0.0; t * cfg.h1]);
        self.lif1.forward(&i1, t, &mut s1, &mut u1);
        let mut currents = Vec::with_capacity(t * cfg.h2);
        let mut spikes = Vec::with_capacity(t * cfg.h2);
        let (mut i2, mut o3) = (vec![0.0; cfg.h2], [0.0f32; ACTION_DIM]);
        let mut out = [0.0f32; ACTION_DIM];
        for s1_t in s1.chunks_exact(cfg.h1) {
            self.fc2.forward(s1_t, 1, &mut i2);
            let s2 = layer2(&i2);
            assert_eq!(
                s2.len(),
                cfg.h2,
                "act_with_layer2: layer2 must return h2 spikes"
            );
            self.fc3.forward(&s2, 1, &mut o3);
            for (a, o) in out.iter_mut().zip(o3) {
                *a += o;
            }
            currents.extend_from_slice(&i2);
            spikes.extend(s2);
        }
        ActorTaps {
            action: out.map(|a| (a / t as f32).tanh()),
            layer2_current: currents,
            layer2_spikes: spikes,
        }
    }

    /// Mean firing rates (spikes per neuron per step) of layers 1 and 2 in the last
    /// [`SpikingActor::forward`]. Log it: near 0 or 1 the surrogate gradient vanishes.
    pub fn firing_rates(&self) -> (f32, f32) {
        let mean = |s: &[f32]| {
            if s.is_empty() {
                0.0
            } else {
                s.iter().sum::<f32>() / s.len() as f32
            }
        };
        (mean(&self.cache.s1), mean(&self.cache.s2))
    }

    /// Rescales `fc1`, then `fc2`, by one positive factor each so that on these observations
    /// (`[batch, obs_dim]`) each layer fires at about `target` (e.g. 0.3). Scaling keeps the
    /// signs, so the constraint still holds. Returns the firing rates reached.
    pub fn calibrate_firing(&mut self, obs: &[f32], batch: usize, target: f32) -> (f32, f32) {
        for layer in 0..2 {
            let original = self.layer(layer).weight.value.clone();
            // Firing rises with the weights' scale (monotone for W ≥ 0, non-negative input):
            // bisect the log of the factor.
            let (mut lo, mut hi) = ((1.0f32 / 64.0).ln(), 64.0f32.ln());
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                self.scale_layer(layer, &original, mid.exp());
                self.forward(obs, batch);
                let rate = if layer == 0 {
                    self.firing_rates().0
                } else {
                    self.firing_rates().1
                };
                if rate < target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            self.scale_layer(layer, &original, (0.5 * (lo + hi)).exp());
        }
        self.forward(obs, batch);
        self.firing_rates()
    }

    fn layer(&self, i: usize) -> &Dense {
        if i == 0 { &self.fc1 } else { &self.fc2 }
    }

    fn scale_layer(&mut self, i: usize, original: &[f32], k: f32) {
        let layer = if i == 0 { &mut self.fc1 } else { &mut self.fc2 };
        for (w, o) in layer.weight.value.iter_mut().zip(original) {
            *w = o * k;
        }
    }

    /// Applies the hardware constraint (clamps `fc1` and `fc2` at 0) when it is on. Call after
    /// every optimizer step.
    pub fn project(&mut self) {
        if self.config.constrained {
            self.fc1.weight.project_nonnegative();
            self.fc2.weight.project_nonnegative();
        }
    }

    /// The trainable tensors: `fc1.weight`, `fc2.weight`, `fc3.weight`.
    pub fn params(&self) -> impl Iterator<Item = &Param> {
        [&self.fc1.weight, &self.fc2.weight, &self.fc3.weight].into_iter()
    }

    /// The trainable tensors, mutably.
    pub fn params_mut(&mut self) -> impl Iterator<Item = &mut Param> {
        [
            &mut self.fc1.weight,
            &mut self.fc2.weight,
            &mut self.fc3.weight,
        ]
        .into_iter()
    }

    /// Sets every gradient to zero.
    pub fn zero_grad(&mut self) {
        self.params_mut().for_each(Param::zero_grad);
    }
}
