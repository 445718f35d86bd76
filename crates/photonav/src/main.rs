//! `photonav`: the command-line front of the photonav toolkit.
//!
//! The binary only parses arguments, turns them into `lab` options, shows progress and
//! prints; every experiment lives in `lab`, every piece of physics or learning below it.

mod cmd;

use clap::{Parser, Subcommand};

/// Photonic spiking TD3 agents for mapless robot navigation.
#[derive(Parser)]
#[command(name = "photonav", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Replay an action file in a scenario and print one JSON line per step.
    Sim(cmd::sim::SimArgs),
    /// Draw a scenario (and optionally a replayed episode) as PNG + SVG.
    Render(cmd::render::RenderArgs),
    /// Measure this machine's speed on the standard workloads.
    Bench(cmd::bench::BenchArgs),
    /// DFB-SA laser neuron: response, threshold, self-pulsation, demo figures.
    Laser(cmd::laser::LaserArgs),
    /// Energy and latency of the laser layer (the paper's estimate).
    Energy(cmd::energy::EnergyArgs),
    /// The whole paper with the bundled model: evaluation, co-inference, energy, report.
    Run(cmd::run::RunArgs),
    /// Regenerate report.md, report.html and figures of a run folder.
    Report(cmd::report::ReportArgs),
    /// Train the spiking TD3 agent into runs/NAME/.
    #[command(
        after_help = "The run folder: config.toml (the resolved config), metrics.csv \
        (one row per evaluation epoch), checkpoint.safetensors (for --resume), \
        model.safetensors (the last epoch's Actor), best.safetensors (the epoch with the best \
        evaluation; ties: the later one), summary.json (the paper's last-20% metric). With \
        [[validation]] entries also selected.safetensors (the best validated epoch) and \
        validation.csv."
    )]
    Train(cmd::train::TrainArgs),
    /// Evaluate a trained Actor on a scenario (its [task], or random episodes) or a suite.
    Eval(cmd::eval::EvalArgs),
    /// Generate benchmark worlds (BARN-style cluttered fields) as scenario files.
    Worlds(cmd::worlds::WorldsArgs),
    /// Run the Actor on recorded observations: action and layer-2 currents/spikes per row.
    Act(cmd::act::ActArgs),
    /// Ablation grid (settings × seeds): run here or as a Slurm array; `collect` aggregates.
    Ablate(cmd::ablate::AblateArgs),
    /// Co-inference: the Actor's layer 2 on the simulated DFB-SA laser array; sweep, export, score.
    Coinfer(cmd::coinfer::CoinferArgs),
    /// Hardware-aware layer 2 without retraining: refit fc2 so that its spikes stay clear
    /// of the lasers' noisy threshold, with the same decisions on the states the Actor visits.
    MarginFit(cmd::margin_fit::MarginFitArgs),
    /// ROS 2 over Zenoh: drive a robot with the Actor, serve the world as a robot, a router.
    Ros(cmd::ros::RosArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Sim(a)) => cmd::sim::run(&a),
        Some(Command::Render(a)) => cmd::render::run(&a),
        Some(Command::Bench(a)) => cmd::bench::run(&a),
        Some(Command::Laser(a)) => cmd::laser::run(&a),
        Some(Command::Energy(a)) => cmd::energy::run(&a),
        Some(Command::Act(a)) => cmd::act::run(&a),
        Some(Command::Train(a)) => cmd::train::run(&a),
        Some(Command::Run(a)) => cmd::run::run(Some(&a)),
        Some(Command::Report(a)) => cmd::report::run(&a),
        Some(Command::Eval(a)) => cmd::eval::run(&a),
        Some(Command::Worlds(a)) => cmd::worlds::run(&a),
        Some(Command::Ablate(a)) => cmd::ablate::run(&a),
        Some(Command::Coinfer(a)) => cmd::coinfer::run(&a),
        Some(Command::MarginFit(a)) => cmd::margin_fit::run(&a),
        Some(Command::Ros(a)) => cmd::ros::run(&a),
        None => cmd::run::run(None),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
