//! Resuming a run keeps the trained Actor: no recalibration, no random warm-up.

use navsim::Scenario;
use td3::{TrainConfig, Trainer};

fn tiny() -> (TrainConfig, Scenario) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let cfg = TrainConfig {
        scenario: format!("{root}/scenarios/empty.toml"),
        total_steps: 400,
        learning_starts: 100,
        batch_size: 16,
        eval_every: 200,
        eval_episodes: 1,
        actor_h1: 16,
        actor_h2: 16,
        critic_hidden: [32, 24],
        ..TrainConfig::default()
    };
    let s = Scenario::from_file(&cfg.scenario).unwrap();
    (cfg, s)
}

#[test]
fn resume_keeps_the_actor_through_the_refill() {
    let (cfg, s) = tiny();
    let mut a = Trainer::new(cfg.clone(), s.clone()).unwrap();
    while !a.finished() {
        a.step().unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("ck.safetensors");
    a.agent.save_checkpoint(&ck).unwrap();
    let probe = [
        2.0f32, 3.0, 1.0, 0.5, 4.0, 2.5, 1.5, 3.5, 2.0, 1.0, 0.8, 2.2, 3.3, 4.4, 1.1, 0.9, 2.7,
        3.1, 1.9, 2.4, 3.0, 0.4, 0.5, 0.1,
    ];
    let before = a.agent.act(&probe);

    let mut cfg2 = cfg.clone();
    cfg2.total_steps = 600;
    let mut b = Trainer::new(cfg2, s).unwrap();
    b.agent.load_checkpoint(&ck).unwrap();
    assert_eq!(
        b.agent.act(&probe),
        before,
        "the checkpoint restores the Actor"
    );
    b.restore_progress(400, 2, None, 1.0).unwrap();
    // The refill (learning_starts steps) must neither update nor rescale the Actor.
    for _ in 0..cfg.learning_starts {
        b.step().unwrap();
    }
    assert_eq!(b.agent.act(&probe), before);
    assert_eq!(b.env_steps(), 400 + cfg.learning_starts);
}
