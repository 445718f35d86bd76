//! `photonav coinfer`: the Actor's layer 2 on the simulated DFB-SA array (the paper's
//! co-inference, [`lab::coinfer`]), its noise sweep, and drive/scope file I/O for a lab.

use anyhow::Result;
use lab::coinfer::{CoinferOptions, SweepOptions, TaskOptions};
use std::path::PathBuf;

/// Arguments of `photonav coinfer` (with no subcommand: the co-inference run itself).
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, allow_negative_numbers = true)]
pub struct CoinferArgs {
    #[command(subcommand)]
    sub: Option<Sub>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Error rate versus the level of the named-source noise model (the paper's rates
    /// marked), versus injection-noise σ and versus device spread (CSV + plots).
    Sweep(SweepArgs),
    /// Write AWG/FPGA drive waveforms and the expected spikes of a task.
    Export(ExportArgs),
    /// Score measured oscilloscope traces against an export's expected spikes.
    Score(ScoreArgs),
}

/// Which task, which model, which slots.
#[derive(clap::Args, Clone)]
struct TaskArgs {
    /// Actor model file (safetensors).
    #[arg(long, default_value = "models/spiking-td3-default.safetensors")]
    model: PathBuf,
    /// `task1`, `task2` (scenarios/taskN.toml) or a scenario file with a [task] section.
    #[arg(long, default_value = "task1")]
    task: String,
    /// Stop the task after this many control steps (default: when the episode ends).
    #[arg(long)]
    max_steps: Option<usize>,
    /// Slot period of the time-multiplexed samples, ns (see the coinfer crate docs).
    #[arg(long, default_value_t = 10.0)]
    period_ns: f64,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct RunArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Non-idealities: `none` (the ideal array: a consistency check), `paper` (the
    /// named-source model at the level that reproduces the paper's rates), `lab`, or a
    /// TOML file (see the coinfer crate's `noise` module).
    #[arg(long, default_value = "none")]
    noise: String,
    /// Seed of every noise stream.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Half-width of the near-threshold band, relative to V_th.
    #[arg(long, default_value_t = coinfer::DEFAULT_MARGIN)]
    margin: f64,
    /// Output folder (default: runs/<time>-coinfer-<task>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object (samples, channels, mismatches, error_rate, false_positives,
    /// false_negatives) and nothing else.
    #[arg(long)]
    json: bool,
}

impl TaskArgs {
    fn options(&self) -> TaskOptions {
        TaskOptions {
            model: self.model.clone(),
            task: self.task.clone(),
            max_steps: self.max_steps,
            period_ns: self.period_ns,
        }
    }
}

/// Runs `photonav coinfer`.
pub fn run(args: &CoinferArgs) -> Result<()> {
    match &args.sub {
        None => run_offline(&args.run),
        Some(Sub::Sweep(a)) => run_sweep(a),
        Some(Sub::Export(a)) => run_export(a),
        Some(Sub::Score(a)) => run_score(a),
    }
}

fn run_offline(a: &RunArgs) -> Result<()> {
    let st = lab::coinfer::study(&CoinferOptions {
        task: a.task.options(),
        noise: a.noise.clone(),
        seed: a.seed,
        margin: a.margin,
        out: a.out.clone(),
    })?;
    if a.json {
        println!("{}", serde_json::to_string(&st.score)?);
    } else {
        println!("{}", lab::coinfer::text::study_text(&st));
    }
    Ok(())
}

// ---- sweep, export, score ----

/// Arguments of `photonav coinfer sweep`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct SweepArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Injection-noise σ values (relative), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = coinfer::sweep::DEFAULT_SIGMAS)]
    sigmas: Vec<f64>,
    /// Device spreads (relative σ of the gain coefficient), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = coinfer::sweep::DEFAULT_SPREADS)]
    spreads: Vec<f64>,
    /// Noise model whose level is swept: `paper` (the named sources), `lab` or a TOML file.
    #[arg(long, default_value = "paper")]
    noise: String,
    /// Levels of that model (multiples of its level-1 σ's), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = coinfer::sweep::DEFAULT_LEVELS)]
    levels: Vec<f64>,
    /// Noise seeds pooled at each level (seed, seed + 1, …).
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder (default: runs/<time>-coinfer-sweep-<task>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object per point and nothing else.
    #[arg(long)]
    json: bool,
}

fn run_sweep(a: &SweepArgs) -> Result<()> {
    let st = lab::coinfer::sweep(&SweepOptions {
        task: a.task.options(),
        sigmas: a.sigmas.clone(),
        spreads: a.spreads.clone(),
        noise: a.noise.clone(),
        levels: a.levels.clone(),
        seeds: a.seeds,
        seed: a.seed,
        out: a.out.clone(),
    })?;
    for line in lab::coinfer::text::sweep_lines(&st, a.json) {
        println!("{line}");
    }
    Ok(())
}

/// Arguments of `photonav coinfer export`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct ExportArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Rows per ns of drive.csv (AWG sample rate), GS/s.
    #[arg(long, default_value_t = 20.0)]
    sample_rate_gsps: f64,
    /// Also write simulated_traces.csv (the simulated laser output, scope layout) at this rate, GS/s.
    #[arg(long)]
    simulate_gsps: Option<f64>,
}

fn run_export(a: &ExportArgs) -> Result<()> {
    let meta = lab::coinfer::export(
        &a.task.options(),
        &a.out,
        a.sample_rate_gsps,
        a.simulate_gsps,
    )?;
    println!(
        "wrote {}: {} channels × {} samples, {} ns slots, drive.csv at {} GS/s",
        a.out.display(),
        meta.channels,
        meta.samples,
        meta.period_ns,
        meta.sample_rate_gsps
    );
    Ok(())
}

/// Arguments of `photonav coinfer score`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct ScoreArgs {
    /// Measured traces: `time_ns,ch0,…` (the export layout) or a single `time,value` channel.
    #[arg(long)]
    traces: PathBuf,
    /// The export folder holding export.json and expected.csv.
    #[arg(long)]
    expected: PathBuf,
    /// Spike threshold in the trace's unit (default: automatic, see the coinfer docs).
    #[arg(long)]
    threshold: Option<f64>,
    /// For a single-channel file: which channel of the export it is.
    #[arg(long)]
    channel: Option<usize>,
    /// Time of slot 0's start in the trace's time base, ns.
    #[arg(long, default_value_t = 0.0)]
    offset_ns: f64,
    /// Print one JSON object (the score) and nothing else.
    #[arg(long)]
    json: bool,
}

fn run_score(a: &ScoreArgs) -> Result<()> {
    let (meta, expected) = coinfer::export::read_expected(&a.expected)?;
    let traces = coinfer::traces::Traces::load(&a.traces)?;
    let th = a.threshold.map_or(
        coinfer::traces::Threshold::Auto,
        coinfer::traces::Threshold::Value,
    );
    let (map, det) =
        coinfer::traces::score(&traces, &meta, &expected, th, a.channel, a.offset_ns * 1e-9)?;
    let s = map.score();
    if a.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "{}: {} samples × {} channels, {} mismatches ({:.3}%): {} extra, {} missed (threshold {:.4e})",
            a.traces.display(),
            s.samples,
            s.channels,
            s.mismatches,
            100.0 * s.error_rate,
            s.false_positives,
            s.false_negatives,
            det.threshold
        );
        for m in map.mismatches().iter().take(20) {
            println!("  sample {} channel {}: {:+}", m.sample, m.channel, m.sign);
        }
    }
    Ok(())
}
