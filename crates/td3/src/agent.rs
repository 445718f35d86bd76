//! The TD3 agent: spiking Actor, twin Critics, their targets, and the update.

use crate::config::{ConfigError, TrainConfig};
use crate::critic::Critic;
use crate::replay::{Batch, ReplayBuffer};
use crate::rng::component_rng;
use nn::{Adam, polyak_params};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use snn::{ACTION_DIM, ActorPenalties, SpikingActor};

/// The TD3 hyperparameters the update uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Td3Params {
    /// Mini-batch size.
    pub batch_size: usize,
    /// Discount γ.
    pub gamma: f32,
    /// Polyak factor τ.
    pub tau: f32,
    /// Std of the target-policy smoothing noise.
    pub policy_noise: f32,
    /// Clip of the smoothing noise.
    pub noise_clip: f32,
    /// Critic updates per Actor update.
    pub policy_delay: u32,
    /// Extra terms of the Actor loss (pre-tanh, layer-2 margin and rate; all 0 = off).
    pub penalties: ActorPenalties,
    /// Relative σ of the stochastic layer 2 in the Actor-loss forward (0 = off).
    pub layer2_current_noise: f32,
}

/// What one update measured (for logs and `metrics.csv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateStats {
    /// `MSE(Q1, y) + MSE(Q2, y)` before the step.
    pub critic_loss: f32,
    /// Mean `Q1(s, a)` over the batch.
    pub q_mean: f32,
    /// `−mean Q1(s, π(s))` on updates that trained the Actor.
    pub actor_loss: Option<f32>,
    /// Actor firing rates (layer 1, layer 2) on those updates.
    pub firing_rates: Option<(f32, f32)>,
}

/// Per-update scratch buffers, kept to avoid allocating in the loop.
#[derive(Clone, Debug, Default)]
struct Scratch {
    next_action: Vec<f32>,
    y: Vec<f32>,
    dq1: Vec<f32>,
    dq2: Vec<f32>,
}

/// A TD3 learner with a spiking Actor.
#[derive(Clone, Debug)]
pub struct Td3 {
    /// The Actor being trained.
    pub actor: SpikingActor,
    /// Its Polyak-averaged target.
    pub actor_target: SpikingActor,
    /// First Critic (also the one the Actor ascends).
    pub critic1: Critic,
    /// Second Critic.
    pub critic2: Critic,
    /// Target of `critic1`.
    pub critic1_target: Critic,
    /// Target of `critic2`.
    pub critic2_target: Critic,
    /// Hyperparameters of the update.
    pub params: Td3Params,
    actor_opt: Adam,
    // One Adam per Critic: Adam is element-wise, so this equals one Adam over both (as in
    // the PyTorch reference) and lets the twins train on two threads.
    critic1_opt: Adam,
    critic2_opt: Adam,
    parallel: bool,
    rng: ChaCha8Rng,
    batch: Batch,
    scratch: Scratch,
    updates: u64,
}

/// Target-policy smoothing: `a' = clip(π'(s') + clip(ε, −c, c), −1, 1)`, `ε ~ N(0, σ²)`.
pub fn smoothed_actions(
    target_actions: &[f32],
    sigma: f32,
    clip: f32,
    rng: &mut impl Rng,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.extend(target_actions.iter().map(|&a| {
        let eps: f32 = StandardNormal.sample(rng);
        (a + (sigma * eps).clamp(-clip, clip)).clamp(-1.0, 1.0)
    }));
}

/// Clipped double-Q target `y = r + γʰ·(1 − terminated)·min(q1', q2')`, `h` the transition's
/// horizon (1, or its n-step length). Truncated transitions carry `terminated = 0` and so
/// bootstrap.
pub fn td_targets(
    reward: &[f32],
    terminated: &[f32],
    horizon: &[u32],
    q1_next: &[f32],
    q2_next: &[f32],
    gamma: f32,
    y: &mut Vec<f32>,
) {
    y.clear();
    y.extend((0..reward.len()).map(|i| {
        // powi(1) is γ itself, so one-step targets are unchanged to the bit.
        let discount = gamma.powi(horizon[i] as i32);
        reward[i] + discount * (1.0 - terminated[i]) * q1_next[i].min(q2_next[i])
    }));
}

/// `mean (q − y)²`, and its gradient `2(q − y)/n` into `dq`.
fn mse_with_grad(q: &[f32], y: &[f32], dq: &mut Vec<f32>) -> f32 {
    let n = q.len() as f32;
    dq.clear();
    dq.extend(q.iter().zip(y).map(|(q, y)| 2.0 * (q - y) / n));
    q.iter().zip(y).map(|(q, y)| (q - y) * (q - y)).sum::<f32>() / n
}

/// One Critic step on the batch: forward, MSE to `y`, backward, Adam. Returns the loss and
/// the mean Q.
fn train_critic(
    critic: &mut Critic,
    opt: &mut Adam,
    b: &Batch,
    y: &[f32],
    dq: &mut Vec<f32>,
) -> (f32, f32) {
    let q = critic.forward(&b.obs, &b.action, b.size);
    let q_mean = q.iter().sum::<f32>() / b.size as f32;
    let loss = mse_with_grad(q, y, dq);
    // Writes the gradients: no zero_grad pass before it.
    critic.backward(dq);
    opt.step(critic.params_mut());
    (loss, q_mean)
}

/// Runs `a` and `b` on two threads when `parallel`, else one after the other.
fn both<A: Send, B: Send>(
    parallel: bool,
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    if parallel {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

impl Td3 {
    /// A fresh learner for `cfg`. Initial weights come from the RNG components `"actor"` and
    /// `"critic"`, mini-batches and smoothing noise from `"update"`; targets start as copies.
    pub fn new(cfg: &TrainConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let actor = SpikingActor::new(cfg.actor_config()?, &mut component_rng(cfg.seed, "actor"));
        let mut critic_rng = component_rng(cfg.seed, "critic");
        let obs_dim = snn::encoding::obs_dim(cfg.obs_history);
        let critic1 = Critic::new(
            obs_dim,
            cfg.critic_hidden,
            cfg.resolved_input_scale(),
            cfg.resolved_lidar_clip(),
            &mut critic_rng,
        );
        let critic2 = Critic::new(
            obs_dim,
            cfg.critic_hidden,
            cfg.resolved_input_scale(),
            cfg.resolved_lidar_clip(),
            &mut critic_rng,
        );
        nn::matmul::set_threads(cfg.threads);
        let params = Td3Params {
            batch_size: cfg.batch_size,
            gamma: cfg.gamma,
            tau: cfg.tau,
            policy_noise: cfg.policy_noise,
            noise_clip: cfg.noise_clip,
            policy_delay: cfg.policy_delay,
            penalties: cfg.actor_penalties(),
            layer2_current_noise: cfg.layer2_current_noise,
        };
        Ok(Self::from_networks(
            actor,
            critic1,
            critic2,
            params,
            cfg.actor_lr,
            cfg.critic_lr,
            component_rng(cfg.seed, "update"),
        ))
    }

    /// A learner from given networks (targets start as copies).
    pub fn from_networks(
        actor: SpikingActor,
        critic1: Critic,
        critic2: Critic,
        params: Td3Params,
        actor_lr: f32,
        critic_lr: f32,
        rng: ChaCha8Rng,
    ) -> Self {
        let actor_opt = Adam::new(actor.params(), actor_lr);
        let critic1_opt = Adam::new(critic1.params(), critic_lr);
        let critic2_opt = Adam::new(critic2.params(), critic_lr);
        Td3 {
            actor_target: actor.clone(),
            critic1_target: critic1.clone(),
            critic2_target: critic2.clone(),
            actor,
            critic1,
            critic2,
            params,
            actor_opt,
            critic1_opt,
            critic2_opt,
            parallel: nn::matmul::threads() > 1,
            rng,
            batch: Batch::default(),
            scratch: Scratch::default(),
            updates: 0,
        }
    }

    /// Updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The Actor's and the Critics' optimizers.
    pub(crate) fn optimizers(&self) -> [&Adam; 3] {
        [&self.actor_opt, &self.critic1_opt, &self.critic2_opt]
    }

    pub(crate) fn optimizers_mut(&mut self) -> [&mut Adam; 3] {
        [
            &mut self.actor_opt,
            &mut self.critic1_opt,
            &mut self.critic2_opt,
        ]
    }

    /// Train the twin Critics on two threads (default: when `matmul::set_threads` > 1 at
    /// construction). Results are identical either way.
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    pub(crate) fn rng_word_pos(&self) -> u128 {
        self.rng.get_word_pos()
    }

    pub(crate) fn restore_counters(&mut self, updates: u64, rng_word_pos: u128) {
        self.updates = updates;
        self.rng.set_word_pos(rng_word_pos);
    }

    /// Rescales the Actor's hidden layers so each fires at about `rate` on these raw
    /// observations (`[batch, obs_dim]`, e.g. the warm-up's), and makes the target Actor a copy
    /// again. Call before the first update. Returns the firing rates reached.
    pub fn calibrate_actor_firing(&mut self, obs: &[f32], batch: usize, rate: f32) -> (f32, f32) {
        let rates = self.actor.calibrate_firing(obs, batch, rate);
        for (t, a) in self.actor_target.params_mut().zip(self.actor.params()) {
            t.value.copy_from_slice(&a.value);
        }
        rates
    }

    /// The deterministic action for one raw observation (evaluation).
    pub fn act(&mut self, obs: &[f32]) -> [f32; ACTION_DIM] {
        self.actor.act(obs)
    }

    /// One TD3 update from a mini-batch of `replay` (CleanRL's `td3_continuous_action.py`
    /// order). The Critics step every call; the Actor and all targets every
    /// `policy_delay`-th call.
    pub fn update(&mut self, replay: &ReplayBuffer) -> UpdateStats {
        self.updates += 1;
        let p = self.params;
        let n = p.batch_size;
        let s = &mut self.scratch;

        // Sample a mini-batch.
        replay.sample_into(n, &mut self.rng, &mut self.batch);
        let b = &self.batch;

        // Target: smoothed target-policy action, then the smaller of the twin target Qs.
        // Easy to overlook: `terminated` masks the bootstrap, truncation does not.
        let next_action = self.actor_target.forward(&b.next_obs, n);
        smoothed_actions(
            next_action,
            p.policy_noise,
            p.noise_clip,
            &mut self.rng,
            &mut s.next_action,
        );
        let (q1_next, q2_next) = both(
            self.parallel,
            || self.critic1_target.forward(&b.next_obs, &s.next_action, n),
            || self.critic2_target.forward(&b.next_obs, &s.next_action, n),
        );
        td_targets(
            &b.reward,
            &b.terminated,
            &b.horizon,
            q1_next,
            q2_next,
            p.gamma,
            &mut s.y,
        );

        // Critic loss MSE(Q1, y) + MSE(Q2, y); one Adam step on each Critic.
        let ((loss1, q_mean), (loss2, _)) = both(
            self.parallel,
            || {
                train_critic(
                    &mut self.critic1,
                    &mut self.critic1_opt,
                    b,
                    &s.y,
                    &mut s.dq1,
                )
            },
            || {
                train_critic(
                    &mut self.critic2,
                    &mut self.critic2_opt,
                    b,
                    &s.y,
                    &mut s.dq2,
                )
            },
        );

        let mut stats = UpdateStats {
            critic_loss: loss1 + loss2,
            q_mean,
            actor_loss: None,
            firing_rates: None,
        };
        if !self.updates.is_multiple_of(p.policy_delay as u64) {
            return stats;
        }

        // Delayed Actor step: loss −mean Q1(s, π(s)) (+ the penalties' terms).
        // Its gradient reaches the Actor through Q1's action input (Critic weights
        // untouched), then surrogate BPTT.
        // The noisy layer 2 draws from the update stream only when it is on, so runs
        // without it keep their numbers.
        let action = if p.layer2_current_noise > 0.0 {
            self.actor
                .forward_noisy(&b.obs, n, p.layer2_current_noise, &mut self.rng)
        } else {
            self.actor.forward(&b.obs, n)
        };
        let q = self.critic1.forward(&b.obs, action, n);
        stats.actor_loss = Some(-q.iter().sum::<f32>() / n as f32);
        stats.firing_rates = Some(self.actor.firing_rates());
        s.dq1.clear();
        s.dq1.resize(n, -1.0 / n as f32);
        let d_action = self.critic1.backward_action(&s.dq1);
        self.actor.zero_grad();
        self.actor.backward_with(d_action, &p.penalties);
        self.actor_opt.step(self.actor.params_mut());
        // Easy to overlook: project onto W ≥ 0 after every Actor step (hardware constraint).
        self.actor.project();

        // Polyak-average all three targets towards their networks.
        polyak_params(self.actor_target.params_mut(), self.actor.params(), p.tau);
        both(
            self.parallel,
            || {
                polyak_params(
                    self.critic1_target.params_mut(),
                    self.critic1.params(),
                    p.tau,
                )
            },
            || {
                polyak_params(
                    self.critic2_target.params_mut(),
                    self.critic2.params(),
                    p.tau,
                )
            },
        );
        stats
    }
}
