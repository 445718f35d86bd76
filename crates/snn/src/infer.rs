//! The Actor on one state at a time, fast: [`ActorInference`], a snapshot of a
//! [`SpikingActor`] whose layers are prepared as matrix-vector kernels ([`nn::MatVec`]:
//! weights transposed once, SIMD chosen at run time, zero spike inputs skipped) and whose
//! buffers are allocated once, so one call does no allocation and starts no thread.
//!
//! It returns bit for bit the numbers of [`SpikingActor::act`], [`SpikingActor::act_with_taps`]
//! and [`SpikingActor::act_with_layer2`] (see `nn::matvec` for why the kernel is exact; the
//! tests check it on random Actors and the bundled model). For T > 1, `act` computes layer 2
//! and 3 of all T steps as one `[T, h]` matrix product (as `SpikingActor::act` does, through
//! gemm, whose summation order differs from a row product), so there this snapshot runs the
//! Actor's own batched code to keep the numbers; `act_with_layer2` is per step and always
//! fast.
//!
//! Use it wherever the weights stay fixed for many calls: evaluation episodes, closed-loop
//! co-inference, `photonav act`. A snapshot does not see later changes to the Actor.

use crate::actor::{ACTION_DIM, ActorTaps, SpikingActor};
use crate::encoding::encode;
use nn::{Lif, MatVec};

/// A [`SpikingActor`] prepared for fast inference on one state (see the module docs).
#[derive(Clone, Debug)]
pub struct ActorInference {
    actor: SpikingActor,
    fc1: MatVec,
    fc2: MatVec,
    fc3: MatVec,
    lif1: Lif,
    lif2: Lif,
    x: Vec<f32>,
    i1: Vec<f32>,
    s1: Vec<f32>,
    u1: Vec<f32>,
    i2: Vec<f32>,
    s2: Vec<f32>,
    u2: Vec<f32>,
}

impl ActorInference {
    /// Prepares a snapshot of `actor`'s current weights and settings.
    pub fn new(actor: &SpikingActor) -> Self {
        let cfg = &actor.config;
        let t = cfg.steps;
        ActorInference {
            fc1: MatVec::new(&actor.fc1),
            fc2: MatVec::new(&actor.fc2),
            fc3: MatVec::new(&actor.fc3),
            lif1: actor.lif1,
            lif2: actor.lif2,
            x: vec![0.0; cfg.input_dim()],
            i1: vec![0.0; cfg.h1],
            s1: vec![0.0; t * cfg.h1],
            u1: vec![0.0; t * cfg.h1],
            i2: vec![0.0; cfg.h2],
            s2: vec![0.0; cfg.h2],
            u2: vec![0.0; cfg.h2],
            actor: actor.clone(),
        }
    }

    /// The Actor this snapshot was taken of.
    pub fn actor(&self) -> &SpikingActor {
        &self.actor
    }

    /// Layer 1 for one raw observation: encode, `fc1`, LIF over T steps into `s1`.
    fn layer1(&mut self, obs: &[f32]) {
        let cfg = &self.actor.config;
        encode(
            obs,
            1,
            &cfg.input_scale,
            cfg.lidar_clip,
            cfg.encoding,
            cfg.history,
            &mut self.x,
        );
        self.fc1.apply(&self.x, &mut self.i1);
        self.lif1
            .forward(&self.i1, cfg.steps, &mut self.s1, &mut self.u1);
    }

    /// T = 1: layers 2 and 3 into `i2`, `s2` and the action.
    fn forward_t1(&mut self, obs: &[f32]) -> [f32; ACTION_DIM] {
        self.layer1(obs);
        self.fc2.apply(&self.s1, &mut self.i2);
        self.lif2.forward(&self.i2, 1, &mut self.s2, &mut self.u2);
        let mut o3 = [0.0f32; ACTION_DIM];
        self.fc3.apply(&self.s2, &mut o3);
        // SpikingActor::run: 0 + o, then tanh(a / T).
        o3.map(|o| ((0.0 + o) / 1.0).tanh())
    }

    /// The action for one raw observation ([`crate::ActorConfig::obs_dim`] values: 24
    /// without history), as [`SpikingActor::act`].
    ///
    /// # Panics
    /// If `obs` does not hold that many values.
    pub fn act(&mut self, obs: &[f32]) -> [f32; ACTION_DIM] {
        if self.actor.config.steps == 1 {
            self.forward_t1(obs)
        } else {
            self.actor.act(obs)
        }
    }

    /// The action with the layer-2 currents and spikes, as [`SpikingActor::act_with_taps`].
    pub fn act_with_taps(&mut self, obs: &[f32]) -> ActorTaps {
        if self.actor.config.steps == 1 {
            let action = self.forward_t1(obs);
            ActorTaps {
                action,
                layer2_current: self.i2.clone(),
                layer2_spikes: self.s2.clone(),
            }
        } else {
            self.actor.act_with_taps(obs)
        }
    }

    /// The action with layer 2's spikes from outside the network, as
    /// [`SpikingActor::act_with_layer2`] (whose docs say what `layer2` sees).
    ///
    /// # Panics
    /// If `layer2` returns a vector whose length is not `h2`.
    pub fn act_with_layer2(
        &mut self,
        obs: &[f32],
        mut layer2: impl FnMut(&[f32]) -> Vec<f32>,
    ) -> ActorTaps {
        self.layer1(obs);
        let (t, h1, h2) = (
            self.actor.config.steps,
            self.actor.config.h1,
            self.actor.config.h2,
        );
        let mut currents = Vec::with_capacity(t * h2);
        let mut spikes = Vec::with_capacity(t * h2);
        let (mut o3, mut out) = ([0.0f32; ACTION_DIM], [0.0f32; ACTION_DIM]);
        for step in 0..t {
            self.fc2
                .apply(&self.s1[step * h1..(step + 1) * h1], &mut self.i2);
            let s2 = layer2(&self.i2);
            assert_eq!(
                s2.len(),
                h2,
                "act_with_layer2: layer2 must return h2 spikes"
            );
            self.fc3.apply(&s2, &mut o3);
            for (a, o) in out.iter_mut().zip(o3) {
                *a += o;
            }
            currents.extend_from_slice(&self.i2);
            spikes.extend(s2);
        }
        ActorTaps {
            action: out.map(|a| (a / t as f32).tanh()),
            layer2_current: currents,
            layer2_spikes: spikes,
        }
    }
}

impl SpikingActor {
    /// A snapshot of this Actor for fast inference on one state at a time
    /// ([`ActorInference`]: same numbers as [`SpikingActor::act`]).
    pub fn inference(&self) -> ActorInference {
        ActorInference::new(self)
    }
}
