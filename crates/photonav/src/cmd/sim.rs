//! `photonav sim`: replay an action file in a scenario, one JSON line per step.

use anyhow::Result;
use lab::figures::world::EpisodePicture;
use navsim::{Env, Pose, Scenario, geometry::Vec2};
use std::path::PathBuf;

/// Arguments of `photonav sim`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SimArgs {
    /// Scenario file (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Start pose `x,y,yaw` (m, m, rad), e.g. `--start -3,-2,0.3`.
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal `x,y` (m).
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// Action file: CSV with `a0,a1` per row (each in [-1, 1]), header optional.
    #[arg(long)]
    pub actions: PathBuf,
    /// Seed: places the scenario's random boxes and drives LiDAR noise. Without it there
    /// are no random boxes (and noise, if any, uses seed 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print one JSON object per step and nothing else.
    #[arg(long)]
    pub json: bool,
    /// Also draw the episode to this PNG (and an SVG beside it).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Runs `photonav sim`.
pub fn run(args: &SimArgs) -> Result<()> {
    let scenario = Scenario::from_file(&args.scenario)?;
    let [x, y, yaw] = super::parse_numbers::<3>("start", &args.start)?;
    let [gx, gy] = super::parse_numbers::<2>("goal", &args.goal)?;
    let actions = lab::input_csv::read_actions(&args.actions)?;
    let mut env = Env::new(scenario, args.seed.unwrap_or(0));
    env.reset_to(Pose::new(x, y, yaw), Vec2::new(gx, gy), args.seed.is_some())?;

    let mut picture = EpisodePicture::new(&env);
    let mut last = None;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    use std::io::Write;
    for a in &actions {
        let o = env.step(*a);
        picture.record(&env, &o);
        let p = env.pose();
        if args.json {
            let line = serde_json::json!({
                "step": env.steps(),
                "obs": env.obs(),
                "reward": o.reward,
                "terminated": o.terminated,
                "truncated": o.truncated,
                "reached": o.reached,
                "collided": o.collided,
                "pose": [p.x, p.y, p.yaw],
            });
            writeln!(out, "{line}")?;
        }
        last = Some(o);
        if o.done() {
            break;
        }
    }
    out.flush()?;
    if !args.json {
        let outcome = match last {
            Some(o) if o.reached => "reached the goal",
            Some(o) if o.collided => "collided",
            Some(o) if o.truncated => "timed out (truncated)",
            Some(_) => "still running when the actions ran out",
            None => "no actions",
        };
        println!(
            "{} steps of {} actions: {outcome}; total reward {:.3}",
            env.steps(),
            actions.len(),
            picture.total_reward()
        );
    }
    if let Some(plot) = &args.plot {
        let (png, svg) = lab::figures::save(
            &picture.finish(&env, "photonav sim"),
            &plot.with_extension(""),
        )?;
        if !args.json {
            println!("wrote {} and {}", png.display(), svg.display());
        }
    }
    Ok(())
}
