//! The Critic `Q(s, a)`: `h = ReLU(l1(s))`, `q = l3(ReLU(l2([h, a])))`, every layer with bias.

use nn::{Dense, Param, activation};
use rand::Rng;
use snn::{ACTION_DIM, OBS_DIM};

/// Activations of the last forward pass (and backward scratch), sized for one batch; all
/// feature-major (`[features, batch]`) but `d_action`, which the Actor reads row by row.
#[derive(Clone, Debug, Default)]
struct Cache {
    batch: usize,
    /// One scaled observation row, before it is scattered feature-major into `x`.
    row: Vec<f32>,
    x: Vec<f32>,
    z1: Vec<f32>,
    x2: Vec<f32>,
    h2: Vec<f32>,
    q: Vec<f32>,
    d_h2: Vec<f32>,
    d_x2: Vec<f32>,
    d_z1: Vec<f32>,
    d_action_fm: Vec<f32>,
    d_action: Vec<f32>,
}

/// One Critic network.
#[derive(Clone, Debug)]
pub struct Critic {
    /// `Linear(obs_dim → hidden1)` on the scaled observation (24 values, more with an
    /// observation history).
    pub l1: Dense,
    /// `Linear(hidden1 + 2 → hidden2)` on `[h, a]`.
    pub l2: Dense,
    /// `Linear(hidden2 → 1)`.
    pub l3: Dense,
    /// Fixed per-feature factor on the raw observation (24 values, as the Actor's).
    pub input_scale: Vec<f32>,
    /// LiDAR clamp before the scaling, as the Actor's.
    pub lidar_clip: Option<f32>,
    cache: Cache,
}

impl Critic {
    /// A Critic of observations of `obs_dim` values (24, the paper's; see
    /// [`snn::encoding::obs_dim`]) with hidden widths `[hidden1, hidden2]` (800, 600 in the
    /// paper), the Actor's fixed input stage (`input_scale`, `lidar_clip`) and PyTorch's
    /// default initialisation.
    pub fn new(
        obs_dim: usize,
        hidden: [usize; 2],
        input_scale: Vec<f32>,
        lidar_clip: Option<f32>,
        rng: &mut impl Rng,
    ) -> Self {
        assert_eq!(
            input_scale.len(),
            OBS_DIM,
            "input_scale must have 24 values"
        );
        Critic {
            l1: Dense::new(obs_dim, hidden[0], true, rng),
            l2: Dense::new(hidden[0] + ACTION_DIM, hidden[1], true, rng),
            l3: Dense::new(hidden[1], 1, true, rng),
            input_scale,
            lidar_clip,
            cache: Cache::default(),
        }
    }

    fn resize(&mut self, batch: usize) {
        let c = &mut self.cache;
        if c.batch == batch && !c.x.is_empty() {
            return;
        }
        let (h1, h2) = (self.l1.out_dim(), self.l2.out_dim());
        c.batch = batch;
        c.row.resize(self.l1.in_dim(), 0.0);
        c.x.resize(batch * self.l1.in_dim(), 0.0);
        c.z1.resize(batch * h1, 0.0);
        c.d_z1.resize(batch * h1, 0.0);
        c.x2.resize(batch * (h1 + ACTION_DIM), 0.0);
        c.d_x2.resize(batch * (h1 + ACTION_DIM), 0.0);
        c.h2.resize(batch * h2, 0.0);
        c.d_h2.resize(batch * h2, 0.0);
        c.q.resize(batch, 0.0);
        c.d_action_fm.resize(batch * ACTION_DIM, 0.0);
        c.d_action.resize(batch * ACTION_DIM, 0.0);
    }

    /// `Q(s, a)` for `batch` raw observations `[batch, 24]` and actions `[batch, 2]`.
    /// Keeps the activations for [`Critic::backward`] / [`Critic::backward_action`].
    ///
    /// Inside, every activation is feature-major (`[features, batch]`): gemm then reads the
    /// weights in place instead of re-packing them on every product (see [`nn::Dense`]).
    pub fn forward(&mut self, obs: &[f32], action: &[f32], batch: usize) -> &[f32] {
        self.resize(batch);
        let h1 = self.l1.out_dim();
        let c = &mut self.cache;
        let d = self.l1.in_dim();
        for (b, o) in obs.chunks_exact(d).take(batch).enumerate() {
            snn::encoding::scale_row(o, &self.input_scale, self.lidar_clip, &mut c.row);
            for (f, &v) in c.row.iter().enumerate() {
                c.x[f * batch + b] = v;
            }
        }
        self.l1.forward_fm(&c.x, batch, &mut c.z1);
        // x2 = [ReLU(z1); a]: the h1 rows of h, then the two action rows.
        let (h, a) = c.x2.split_at_mut(h1 * batch);
        for (r, &z) in h.iter_mut().zip(&c.z1) {
            *r = z.max(0.0);
        }
        for (b, act) in action.chunks_exact(ACTION_DIM).take(batch).enumerate() {
            for (k, &v) in act.iter().enumerate() {
                a[k * batch + b] = v;
            }
        }
        self.l2.forward_fm(&c.x2, batch, &mut c.h2);
        activation::relu(&mut c.h2);
        self.l3.forward_fm(&c.h2, batch, &mut c.q);
        &c.q
    }

    /// Backward for `dq = dL/dQ` (`[batch]`) at the last forward: writes every weight and
    /// bias gradient (overwriting what was there, so no `zero_grad` is needed before it).
    pub fn backward(&mut self, dq: &[f32]) {
        let c = &mut self.cache;
        let b = c.batch;
        let h1 = self.l1.out_dim();
        self.l3.backward_fm(&c.h2, dq, b, Some(&mut c.d_h2), false);
        activation::relu_backward(&c.h2, &mut c.d_h2);
        self.l2
            .backward_fm(&c.x2, &c.d_h2, b, Some(&mut c.d_x2), false);
        // Only the h rows of [h; a] lead back to l1; ReLU'(z1) read from x2.
        for ((d, &g), &h) in c.d_z1.iter_mut().zip(&c.d_x2[..h1 * b]).zip(&c.x2) {
            *d = if h > 0.0 { g } else { 0.0 };
        }
        self.l1.backward_fm(&c.x, &c.d_z1, b, None, false);
    }

    /// `dL/da` (`[batch, 2]`) for `dq = dL/dQ` at the last forward, without touching any
    /// parameter gradient: the path the Actor's loss takes through Q1.
    pub fn backward_action(&mut self, dq: &[f32]) -> &[f32] {
        let c = &mut self.cache;
        let b = c.batch;
        let h1 = self.l1.out_dim();
        self.l3.input_grad_fm(dq, b, &mut c.d_h2);
        activation::relu_backward(&c.h2, &mut c.d_h2);
        self.l2
            .input_grad_cols_fm(&c.d_h2, b, h1..h1 + ACTION_DIM, &mut c.d_action_fm);
        for (k, row) in c.d_action_fm.chunks_exact(b).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                c.d_action[j * ACTION_DIM + k] = v;
            }
        }
        &c.d_action
    }

    /// The trainable tensors: l1, l2, l3 weight and bias.
    pub fn params(&self) -> impl Iterator<Item = &Param> {
        self.l1
            .params()
            .chain(self.l2.params())
            .chain(self.l3.params())
    }

    /// The trainable tensors, mutably.
    pub fn params_mut(&mut self) -> impl Iterator<Item = &mut Param> {
        self.l1
            .params_mut()
            .chain(self.l2.params_mut())
            .chain(self.l3.params_mut())
    }

    /// Sets every gradient to zero.
    pub fn zero_grad(&mut self) {
        self.params_mut().for_each(Param::zero_grad);
    }
}
