//! The training loop: act → step → store → update, with evaluation epochs.
//!
//! [`Trainer::step`] is one iteration of CleanRL's `td3_continuous_action.py` loop; the
//! binary calls it until [`Trainer::finished`], writing each [`EpochMetrics`] it returns.

use crate::curriculum::Curriculum;
use crate::evaluate::{EvalSummary, evaluate};
use crate::{ConfigError, Explorer, NStep, ReplayBuffer, Td3, TrainConfig, UpdateStats};
use navsim::{Env, NavError, Scenario, WorldMix, WorldSource};
use serde::{Deserialize, Serialize};

/// One row of `metrics.csv`: an evaluation epoch. Columns missing from an older file
/// read as 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EpochMetrics {
    /// Epoch number, from 1.
    pub epoch: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Mean evaluation episode return.
    pub avg_reward: f64,
    /// Evaluation success rate.
    pub success_rate: f64,
    /// Evaluation collision rate.
    pub collision_rate: f64,
    /// Evaluation timeout rate.
    pub timeout_rate: f64,
    /// Mean critic loss over the epoch's updates.
    pub critic_loss: f64,
    /// Mean actor loss over the epoch's actor updates.
    pub actor_loss: f64,
    /// Mean Q of the sampled batches.
    pub mean_q: f64,
    /// Wall-clock seconds since the run started.
    pub wall_s: f64,
    /// Training goal radius of the curriculum at the epoch's end (m; 0 = anywhere).
    pub goal_radius: f64,
    /// Training episodes that reached the goal during the epoch (fraction).
    pub train_success_rate: f64,
    /// Mean firing rate of spiking layer 1 in the epoch's actor updates.
    pub firing_l1: f64,
    /// Mean firing rate of spiking layer 2.
    pub firing_l2: f64,
}

/// Column names of `metrics.csv`, in order.
pub const METRICS_COLUMNS: [&str; 14] = [
    "epoch",
    "env_steps",
    "avg_reward",
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "critic_loss",
    "actor_loss",
    "mean_q",
    "wall_s",
    "goal_radius",
    "train_success_rate",
    "firing_l1",
    "firing_l2",
];

impl EpochMetrics {
    /// The row from values in [`METRICS_COLUMNS`] order (the inverse of
    /// [`EpochMetrics::values`]; counts are whole numbers written as f64).
    pub fn from_values(v: [f64; 14]) -> Self {
        EpochMetrics {
            epoch: v[0] as u64,
            env_steps: v[1] as u64,
            avg_reward: v[2],
            success_rate: v[3],
            collision_rate: v[4],
            timeout_rate: v[5],
            critic_loss: v[6],
            actor_loss: v[7],
            mean_q: v[8],
            wall_s: v[9],
            goal_radius: v[10],
            train_success_rate: v[11],
            firing_l1: v[12],
            firing_l2: v[13],
        }
    }

    /// The row's values in [`METRICS_COLUMNS`] order.
    pub fn values(&self) -> [f64; 14] {
        [
            self.epoch as f64,
            self.env_steps as f64,
            self.avg_reward,
            self.success_rate,
            self.collision_rate,
            self.timeout_rate,
            self.critic_loss,
            self.actor_loss,
            self.mean_q,
            self.wall_s,
            self.goal_radius,
            self.train_success_rate,
            self.firing_l1,
            self.firing_l2,
        ]
    }
}

/// Errors of the training loop.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The scenario could not be loaded or an episode could not be placed.
    #[error(transparent)]
    Env(#[from] NavError),
    /// A `[[mix]]` (or `[[validation]]`) scenario file could not be loaded.
    #[error("config field `{list}[{index}].scenario` = \"{path}\": {error}")]
    MixScenario {
        /// The list: `mix` or `validation`.
        list: &'static str,
        /// The entry's index.
        index: usize,
        /// The file as written.
        path: String,
        /// Why it failed.
        error: NavError,
    },
    /// The scenario's observations do not fit the Actor's input.
    #[error(
        "{scenario}: lidar.sectors = {sectors} gives observations of {found} values, but the \
         spiking Actor takes {expected} ({} sectors + 4)",
        expected - 4
    )]
    ObsWidth {
        /// The scenario file.
        scenario: String,
        /// Its sector count.
        sectors: usize,
        /// Its observation width.
        found: usize,
        /// The Actor's input width.
        expected: usize,
    },
}

/// Running means of the update statistics within an epoch.
#[derive(Clone, Debug, Default)]
struct EpochAccumulator {
    critic_loss: f64,
    q: f64,
    updates: u64,
    actor_loss: f64,
    firing: (f64, f64),
    actor_updates: u64,
    episodes: u64,
    successes: u64,
}

impl EpochAccumulator {
    fn add(&mut self, s: &UpdateStats) {
        self.critic_loss += f64::from(s.critic_loss);
        self.q += f64::from(s.q_mean);
        self.updates += 1;
        if let Some(a) = s.actor_loss {
            self.actor_loss += f64::from(a);
            self.actor_updates += 1;
        }
        if let Some((l1, l2)) = s.firing_rates {
            self.firing.0 += f64::from(l1);
            self.firing.1 += f64::from(l2);
        }
    }
    fn mean(sum: f64, n: u64) -> f64 {
        if n == 0 { 0.0 } else { sum / n as f64 }
    }
}

/// A whole training run in progress.
pub struct Trainer {
    /// The hyperparameters.
    pub cfg: TrainConfig,
    /// The learner (Actor, Critics, targets, optimizers).
    pub agent: Td3,
    explorer: Explorer,
    replay: ReplayBuffer,
    /// Folds rewards into n-step transitions before they reach `replay`.
    nstep: NStep,
    env: Env,
    /// Training worlds drawn per episode (`[[mix]]`); `None`: every episode in `env`'s.
    mix: Option<WorldMix>,
    /// Training episodes started per mix entry.
    mix_episodes: Vec<u64>,
    eval_scenario: Scenario,
    /// The `[[validation]]` worlds, loaded once; each validation draws from a fresh copy,
    /// so every one meets the same episodes. `None` without entries.
    validation: Option<WorldMix>,
    curriculum: Curriculum,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    step: u64,
    epoch: u64,
    acc: EpochAccumulator,
    wall_offset: f64,
    started: std::time::Instant,
    /// A fresh run explores uniformly and calibrates firing once warm-up ends; a resumed
    /// run keeps its trained Actor (and, without a saved buffer, refills it with that Actor).
    fresh: bool,
}

/// Seed offset of the training environment and of the evaluation episodes.
const ENV_SEED: u64 = 0x5eed_0e17;
const EVAL_SEED: u64 = 0xe7a1_0000;
/// Seed offset of the world mix's draws.
const MIX_SEED: u64 = 0x0a11_3e1d;

/// What the Actor did on a run's validation episodes (`[[validation]]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// The evaluation epoch validated.
    pub epoch: u64,
    /// Environment steps at that epoch.
    pub env_steps: u64,
    /// Fraction of the episodes that reached the goal.
    pub success_rate: f64,
    /// Fraction that collided.
    pub collision_rate: f64,
    /// Mean episode reward.
    pub avg_reward: f64,
}

/// The training world mix of `cfg` (`None` when `mix` is empty): scenario files loaded (an
/// unreadable or invalid one is an error naming `mix[i].scenario`), generators as named.
pub fn load_mix(cfg: &TrainConfig) -> Result<Option<WorldMix>, TrainError> {
    mix_from_entries(&cfg.mix, cfg.seed ^ MIX_SEED, cfg.world_overrides())
}

/// A world mix from `[[mix]]` entries already validated (exactly one of `scenario` and
/// `kind` each), drawn with `seed`; `None` when there are none. Errors as [`load_mix`].
pub fn mix_from_entries(
    mix: &[crate::config::MixEntry],
    seed: u64,
    overrides: navsim::WorldOverrides,
) -> Result<Option<WorldMix>, TrainError> {
    entries_to_mix("mix", mix, seed, overrides)
}

/// [`mix_from_entries`] for the list `list` (`mix`, `validation`), whose name errors carry.
fn entries_to_mix(
    list: &'static str,
    mix: &[crate::config::MixEntry],
    seed: u64,
    overrides: navsim::WorldOverrides,
) -> Result<Option<WorldMix>, TrainError> {
    if mix.is_empty() {
        return Ok(None);
    }
    let mut entries = Vec::with_capacity(mix.len());
    for (index, e) in mix.iter().enumerate() {
        let source = match (&e.scenario, e.kind) {
            (Some(path), _) => {
                let sc = Scenario::from_file(path).map_err(|error| TrainError::MixScenario {
                    list,
                    index,
                    path: path.clone(),
                    error,
                })?;
                if sc.spec.lidar.sectors + 4 != snn::OBS_DIM {
                    return Err(TrainError::ObsWidth {
                        scenario: format!("{list}[{index}].scenario = {path}"),
                        sectors: sc.spec.lidar.sectors,
                        found: sc.spec.lidar.sectors + 4,
                        expected: snn::OBS_DIM,
                    });
                }
                WorldSource::Scenario(Box::new(sc))
            }
            (None, Some(k)) => WorldSource::Generated(k.world_kind()),
            (None, None) => unreachable!("validate() requires scenario or kind"),
        };
        entries.push((source, e.weight));
    }
    Ok(Some(WorldMix::new(entries, seed, overrides)?))
}

impl Trainer {
    /// A fresh run of `cfg` on `scenario`.
    pub fn new(cfg: TrainConfig, scenario: Scenario) -> Result<Self, TrainError> {
        cfg.validate()?;
        // Loaded here, so an unreadable validation world fails now, not half-way through.
        let validation = entries_to_mix(
            "validation",
            &cfg.validation,
            cfg.validation_seed,
            navsim::WorldOverrides::default(),
        )?;
        // Checked here, at load, rather than by an assertion deep in the first replay push.
        let found = scenario.spec.lidar.sectors + 4;
        if found != snn::OBS_DIM {
            return Err(TrainError::ObsWidth {
                scenario: scenario.source.clone(),
                sectors: scenario.spec.lidar.sectors,
                found,
                expected: snn::OBS_DIM,
            });
        }
        let agent = Td3::new(&cfg)?;
        let explorer = Explorer::new(&cfg);
        let replay =
            ReplayBuffer::with_obs_dim(cfg.buffer_size, snn::encoding::obs_dim(cfg.obs_history));
        let mut mix = load_mix(&cfg)?;
        if let Some(m) = &mut mix {
            m.set_history(cfg.obs_history);
        }
        let curriculum = Curriculum::new(
            cfg.curriculum_start,
            cfg.curriculum_step,
            cfg.curriculum_window,
            cfg.curriculum_successes,
        );
        let mut mix_episodes = vec![0u64; cfg.mix.len()];
        let env = match &mut mix {
            Some(m) if cfg.mix_from_step.is_none_or(|n| n == 0) => {
                let ep = m.next_episode(curriculum.radius())?;
                mix_episodes[ep.entry] += 1;
                ep.env
            }
            _ => {
                let mut train_scenario = scenario.clone();
                cfg.world_overrides().apply(&mut train_scenario);
                let mut env = Env::new(train_scenario, cfg.seed ^ ENV_SEED);
                env.set_history(cfg.obs_history)?;
                env.set_goal_radius(curriculum.radius());
                env.reset()?;
                env
            }
        };
        let obs: Vec<f32> = env.obs().iter().map(|v| *v as f32).collect();
        let next_obs = obs.clone();
        let nstep = NStep::new(cfg.n_step, cfg.gamma);
        Ok(Trainer {
            cfg,
            agent,
            explorer,
            replay,
            nstep,
            env,
            mix,
            mix_episodes,
            eval_scenario: scenario,
            validation,
            curriculum,
            obs,
            next_obs,
            step: 0,
            epoch: 0,
            acc: EpochAccumulator::default(),
            wall_offset: 0.0,
            started: std::time::Instant::now(),
            fresh: true,
        })
    }

    /// Environment steps taken.
    pub fn env_steps(&self) -> u64 {
        self.step
    }

    /// Epochs finished.
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// Whether the run has taken all its steps.
    pub fn finished(&self) -> bool {
        self.step >= self.cfg.total_steps
    }

    /// Training episodes started so far per `[[mix]]` entry (empty without a mix).
    pub fn mix_episodes(&self) -> &[u64] {
        &self.mix_episodes
    }

    /// The training environment of the episode in progress.
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// Starts the next training episode: a world drawn from the mix (once `mix_from_step`
    /// is reached), or a reset of the one scenario, with the curriculum's goal radius.
    fn next_episode(&mut self) -> Result<(), TrainError> {
        let radius = self.curriculum.radius();
        let mix_on = self.cfg.mix_from_step.is_none_or(|n| self.step >= n);
        match &mut self.mix {
            Some(m) if mix_on => {
                let ep = m.next_episode(radius)?;
                self.mix_episodes[ep.entry] += 1;
                self.env = ep.env;
            }
            _ => {
                self.env.set_goal_radius(radius);
                self.env.reset()?;
            }
        }
        for (o, v) in self.obs.iter_mut().zip(self.env.obs()) {
            *o = *v as f32;
        }
        Ok(())
    }

    /// The curriculum's current training goal radius.
    pub fn goal_radius(&self) -> Option<f64> {
        self.curriculum.radius()
    }

    /// Seconds of wall time in this run (including earlier sessions when resumed).
    pub fn wall_s(&self) -> f64 {
        self.wall_offset + self.started.elapsed().as_secs_f64()
    }

    /// The replay buffer (to save it beside a checkpoint).
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// The replay buffer, to load a saved one into ([`ReplayBuffer::load`]) when resuming.
    pub fn replay_mut(&mut self) -> &mut ReplayBuffer {
        &mut self.replay
    }

    /// Puts a resumed run's counters back: steps, epochs, curriculum radius, wall time.
    /// Unless a saved replay buffer is loaded ([`Trainer::replay_mut`]), the buffer starts
    /// empty and refills for `learning_starts` steps (acting with the loaded Actor and
    /// exploration noise, no recalibration) before updates resume.
    pub fn restore_progress(
        &mut self,
        env_steps: u64,
        epoch: u64,
        goal_radius: Option<f64>,
        wall_s: f64,
    ) -> Result<(), TrainError> {
        self.step = env_steps;
        self.epoch = epoch;
        self.curriculum.set_radius(goal_radius);
        self.env.set_goal_radius(goal_radius);
        self.wall_offset = wall_s;
        self.started = std::time::Instant::now();
        self.fresh = false;
        if self.mix.is_some() {
            // The first episode was drawn with the starting radius: draw it again (the mix
            // restarts from its seed; its state is not in the checkpoint).
            self.next_episode()?;
        }
        Ok(())
    }

    /// One environment step (and the updates that follow it); returns the epoch's metrics
    /// when this step ends an evaluation epoch.
    pub fn step(&mut self) -> Result<Option<EpochMetrics>, TrainError> {
        let cfg = &self.cfg;
        // 1. Act: random warm-up, then the policy with exploration (noise or forced turn).
        let warming_up = self.replay.len() < cfg.learning_starts as usize;
        let action = if warming_up && self.fresh {
            self.explorer.random_action()
        } else {
            let a = self.agent.act(&self.obs);
            self.explorer.action(a, &self.obs, self.step)
        };

        // 2. Step the environment.
        let sectors = self.env.lidar().sectors;
        let goal_before = navsim::episode::goal_distance(&self.obs, sectors);
        let out = self.env.step([f64::from(action[0]), f64::from(action[1])]);
        for (o, v) in self.next_obs.iter_mut().zip(self.env.obs()) {
            *o = *v as f32;
        }
        let goal_after = navsim::episode::goal_distance(&self.next_obs, sectors);
        let reward = out.reward as f32
            + navsim::episode::progress_bonus(cfg.progress_reward, goal_before, goal_after);

        // 3. Store (through the n-step window). Easy to overlook: only a terminal state cuts
        //    the bootstrap; a truncation at max_steps is stored as non-terminal.
        self.nstep.push(
            &mut self.replay,
            &self.obs,
            &action,
            reward,
            &self.next_obs,
            out.terminated,
            out.done(),
        );
        std::mem::swap(&mut self.obs, &mut self.next_obs);
        if out.done() {
            self.acc.episodes += 1;
            self.acc.successes += u64::from(out.reached);
            self.curriculum.record(out.reached);
            self.explorer.end_episode();
            self.next_episode()?;
        }
        self.step += 1;

        // Easy to overlook: with W ≥ 0, no biases and PyTorch's init no neuron fires at
        // first, so the surrogate gradient is tiny; once, when warm-up ends, rescale the
        // hidden layers so `init_firing_rate` of them fire on the warm-up states.
        if self.fresh
            && warming_up
            && self.replay.len() == self.cfg.learning_starts as usize
            && self.cfg.init_firing_rate > 0.0
        {
            let n = self.replay.len().min(2048);
            let mut batch = crate::Batch::default();
            let mut rng = crate::component_rng(self.cfg.seed, "calibrate");
            self.replay.sample_into(n, &mut rng, &mut batch);
            self.agent
                .calibrate_actor_firing(&batch.obs, n, self.cfg.init_firing_rate);
        }

        // 4. Learn: the TD3 update (critics every call, actor + targets every
        //    `policy_delay`-th) once the buffer holds enough transitions.
        if !warming_up && self.replay.len() >= self.cfg.batch_size {
            for _ in 0..self.cfg.updates_per_step {
                let stats = self.agent.update(&self.replay);
                self.acc.add(&stats);
            }
        }

        // 5. Evaluate every `eval_every` steps on fresh episodes with goals anywhere.
        if self.step.is_multiple_of(self.cfg.eval_every) || self.finished() {
            return Ok(Some(self.end_epoch()?));
        }
        Ok(None)
    }

    /// Evaluation on the full task: `eval_episodes` episodes, new ones every epoch (seeded
    /// by the run's seed and the epoch number).
    ///
    /// Why new ones: replaying one fixed set every epoch made the last-20% summary flatter
    /// the policy (seed 0 at 250k steps: 77% on its 10 fixed episodes, 65% on 100 fresh ones).
    pub fn evaluate(&mut self) -> Result<EvalSummary, TrainError> {
        let seed = (self.cfg.seed ^ EVAL_SEED).wrapping_add(self.epoch << 32);
        let mut env = Env::new(self.eval_scenario.clone(), seed);
        Ok(evaluate(
            &mut self.agent.actor,
            &mut env,
            self.cfg.eval_episodes as usize,
        )?)
    }

    /// Whether the epoch that has just ended is validated: `[[validation]]` is set and the
    /// run is at or past `validation_from_step` (half the run when unset).
    pub fn validates_now(&self) -> bool {
        let from = self
            .cfg
            .validation_from_step
            .unwrap_or(self.cfg.total_steps / 2);
        !self.cfg.validation.is_empty() && self.step >= from
    }

    /// Runs the Actor's deterministic policy on the run's validation episodes: drawn from
    /// `[[validation]]` by `validation_seed` alone (the same episodes at every epoch and
    /// for every seed; goals anywhere, the worlds as written), so epochs can be compared.
    /// Touches no training state.
    pub fn validate(&mut self) -> Result<Validation, TrainError> {
        let mut mix = self.validation.clone().ok_or(ConfigError::Invalid {
            field: "validation",
            msg: "needs at least one `[[validation]]` entry".into(),
        })?;
        mix.set_history(self.agent.actor.config.history);
        let n = self.cfg.validation_episodes;
        let (mut reached, mut collided, mut reward) = (0u32, 0u32, 0.0);
        for _ in 0..n {
            let mut ep = mix.next_episode(None)?;
            let r = crate::evaluate::run_episode(&mut self.agent.actor, &mut ep.env, |_, _| {});
            reached += u32::from(r.reached);
            collided += u32::from(r.collided);
            reward += r.reward;
        }
        let per = f64::from(n.max(1));
        Ok(Validation {
            epoch: self.epoch,
            env_steps: self.step,
            success_rate: f64::from(reached) / per,
            collision_rate: f64::from(collided) / per,
            avg_reward: reward / per,
        })
    }

    fn end_epoch(&mut self) -> Result<EpochMetrics, TrainError> {
        let eval = self.evaluate()?;
        self.epoch += 1;
        let a = std::mem::take(&mut self.acc);
        let m = EpochMetrics {
            epoch: self.epoch,
            env_steps: self.step,
            avg_reward: eval.avg_reward,
            success_rate: eval.success_rate,
            collision_rate: eval.collision_rate,
            timeout_rate: eval.timeout_rate,
            critic_loss: EpochAccumulator::mean(a.critic_loss, a.updates),
            actor_loss: EpochAccumulator::mean(a.actor_loss, a.actor_updates),
            mean_q: EpochAccumulator::mean(a.q, a.updates),
            wall_s: self.wall_s(),
            goal_radius: self.curriculum.radius().unwrap_or(0.0),
            train_success_rate: EpochAccumulator::mean(a.successes as f64, a.episodes),
            firing_l1: EpochAccumulator::mean(a.firing.0, a.actor_updates),
            firing_l2: EpochAccumulator::mean(a.firing.1, a.actor_updates),
        };
        Ok(m)
    }
}
