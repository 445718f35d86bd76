//! Training over a `[[mix]]` of worlds: episodes come from the entries by weight, the same
//! seed gives the same episodes, `mix_from_step` holds the mix back until that step, and a
//! bad entry is an error naming it.

use navsim::Scenario;
use td3::{MixEntry, MixKind, TrainConfig, Trainer};

fn small(mix: Vec<MixEntry>, seed: u64) -> TrainConfig {
    TrainConfig {
        seed,
        total_steps: 100_000,
        // Random actions only: no update runs, so the test is about the episode stream.
        learning_starts: 100_000,
        batch_size: 8,
        actor_h1: 8,
        actor_h2: 8,
        critic_hidden: [8, 8],
        threads: 1,
        mix,
        ..TrainConfig::default()
    }
}

fn entry(kind: MixKind, weight: f64) -> MixEntry {
    MixEntry {
        scenario: None,
        kind: Some(kind),
        weight,
    }
}

/// The bundled arena: the evaluation scenario and a mix entry of the tests below.
const ARENA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/arena.toml");

fn arena() -> Scenario {
    Scenario::from_file(ARENA).unwrap()
}

#[test]
fn episodes_follow_the_weights_and_the_seed() {
    let file = ARENA.to_string();
    let mix = vec![
        MixEntry {
            scenario: Some(file),
            kind: None,
            weight: 1.0,
        },
        entry(MixKind::Corridor, 3.0),
    ];
    let run = |seed| {
        let mut t = Trainer::new(small(mix.clone(), seed), arena()).unwrap();
        let mut obs_trace = Vec::new();
        while t.mix_episodes().iter().sum::<u64>() < 100 {
            t.step().unwrap();
            if t.env_steps().is_multiple_of(997) {
                obs_trace.push(t.env().obs().to_vec());
            }
        }
        (t.mix_episodes().to_vec(), obs_trace)
    };
    let (counts, trace) = run(4);
    // 100 episodes at 1 : 3: expected 25 and 75, binomial std √(100·3/16) ≈ 4.3; ±4σ.
    assert_eq!(counts.iter().sum::<u64>(), 100);
    assert!((counts[0] as f64 - 25.0).abs() < 17.3, "{counts:?}");
    assert_eq!(
        run(4),
        (counts.clone(), trace.clone()),
        "same seed, same episodes"
    );
    assert_ne!(run(5).1, trace, "another seed, other episodes");
}

#[test]
fn with_mix_from_step_the_mix_starts_there() {
    let cfg = TrainConfig {
        mix_from_step: Some(3_000),
        ..small(vec![entry(MixKind::Clutter, 1.0)], 2)
    };
    let mut t = Trainer::new(cfg, arena()).unwrap();
    let arena_obstacles = t.env().world().shapes().len();
    while t.env_steps() < 3_000 {
        t.step().unwrap();
        assert_eq!(t.mix_episodes(), &[0], "step {}", t.env_steps());
    }
    // The episode in progress at step 3,000 ends in the arena; the next one is a clutter world.
    while t.mix_episodes()[0] == 0 {
        t.step().unwrap();
        assert!(
            t.env_steps() < 3_000 + 2_000,
            "no mix episode after the switch"
        );
    }
    assert_ne!(t.env().world().shapes().len(), arena_obstacles);
}

#[test]
fn a_missing_mix_file_is_named() {
    let mix = vec![
        entry(MixKind::Rooms, 1.0),
        MixEntry {
            scenario: Some("no/such/world.toml".into()),
            kind: None,
            weight: 1.0,
        },
    ];
    let e = Trainer::new(small(mix, 0), arena())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("mix[1].scenario") && e.contains("no/such/world.toml"),
        "{e}"
    );
}

/// `obs_history = 1`: every world of the mix, the updates and the epoch evaluation see
/// 44-value observations (24 + the scan before), and the Actor's fc1 reads all of them.
#[test]
fn obs_history_reaches_every_world_and_the_networks() {
    let mix = vec![entry(MixKind::Clutter, 1.0), entry(MixKind::Rooms, 1.0)];
    let cfg = TrainConfig {
        learning_starts: 64,
        total_steps: 400,
        eval_every: 200,
        eval_episodes: 2,
        obs_history: 1,
        ..small(mix, 4)
    };
    let mut t = Trainer::new(cfg, arena()).unwrap();
    assert_eq!(t.agent.actor.fc1.weight.shape, vec![8, 44]);
    assert_eq!(t.agent.critic1.l1.weight.shape, vec![8, 44]);
    let mut epochs = 0;
    while t.env_steps() < 400 {
        assert_eq!(t.env().obs_dim(), 44, "step {}", t.env_steps());
        if let Some(m) = t.step().unwrap() {
            assert!(m.critic_loss.is_finite());
            epochs += 1;
        }
    }
    assert_eq!(epochs, 2);
}
