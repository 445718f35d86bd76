//! `photonav ablate`: a grid of settings × seeds, run here (`--jobs N`) or emitted as a Slurm
//! array (`--emit-slurm DIR`), and `photonav ablate collect OUT` for the tables and figure.

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use lab::ablation::aggregate::{self, CSV_FILE, FIGURE_STEM, MD_FILE};
use lab::ablation::local::{JobEvent, Outcome, execute};
use lab::ablation::slurm::{MANIFEST_FILE, Resources, SCRIPT_FILE};
use lab::ablation::{Job, LOG_FILE, prepare_all};
use lab::runs::write_atomic;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `photonav ablate`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, allow_negative_numbers = true)]
pub struct AblateArgs {
    #[command(subcommand)]
    pub action: Option<AblateAction>,
    /// Grid file (TOML): `base`, `seeds`, `[overrides]`, `[[setting]]`s.
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Ablation folder; runs go to OUT/<setting>/seed-<s>/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Training processes at once (each uses its config's `threads`).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Do not train: write DIR/manifest.txt and DIR/ablation.sbatch for a Slurm array.
    #[arg(long, value_name = "DIR")]
    pub emit_slurm: Option<PathBuf>,
    /// Slurm: time limit per run.
    #[arg(long, default_value = "04:00:00")]
    pub slurm_time: String,
    /// Slurm: CPUs per run (default: the largest `threads` of the grid's runs).
    #[arg(long)]
    pub slurm_cpus: Option<usize>,
    /// Slurm: memory per run.
    #[arg(long, default_value = "4G")]
    pub slurm_mem: String,
    /// Slurm: partition.
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// Slurm: at most this many runs at once.
    #[arg(long)]
    pub slurm_max_running: Option<usize>,
    /// Slurm: a further `#SBATCH` option, verbatim (repeatable), e.g. `--account=lab`.
    #[arg(long, value_name = "OPTION")]
    pub sbatch_option: Vec<String>,
    /// No progress bar (one line per finished run instead).
    #[arg(long)]
    pub quiet: bool,
}

/// Subcommands of `photonav ablate`.
#[derive(clap::Subcommand)]
pub enum AblateAction {
    /// Aggregate whatever has finished in an ablation folder (wherever it ran).
    Collect {
        /// The ablation folders (each holds a plan.json); each gets its own report.
        #[arg(required = true, num_args = 1..=16)]
        out: Vec<PathBuf>,
        /// Also write one page holding every folder's report as a section, e.g.
        /// `docs/results/ablation.md` (it reads only the files that `git` keeps).
        #[arg(long, value_name = "FILE.md")]
        page: Option<PathBuf>,
        /// Markdown placed under the page's title (hand-written context; with `--page`).
        #[arg(long, value_name = "FILE.md", requires = "page")]
        preface: Option<PathBuf>,
        /// Fresh episodes on which each finished run's final Actor is evaluated (kept in
        /// the run folder's final-eval.json, so a second collect does not rerun them).
        #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        eval_episodes: u64,
        /// Seed of those episodes (the same for every run).
        #[arg(long, default_value_t = 0)]
        eval_seed: u64,
        /// Do not run missing final evaluations (use those already kept).
        #[arg(long)]
        no_eval: bool,
    },
}

/// Runs `photonav ablate`.
pub fn run(args: &AblateArgs) -> Result<()> {
    if let Some(AblateAction::Collect {
        out,
        page,
        preface,
        eval_episodes,
        eval_seed,
        no_eval,
    }) = &args.action
    {
        let spec = aggregate::FinalEvalSpec {
            episodes: *eval_episodes as usize,
            seed: *eval_seed,
        };
        let mut reports = Vec::new();
        for dir in out {
            reports.push(collect(dir, spec, !no_eval)?);
        }
        if let Some(page) = page {
            let text = match preface {
                Some(p) => limits::read_to_string(p)
                    .with_context(|| format!("cannot read the preface {}", p.display()))?,
                None => String::new(),
            };
            let command = std::iter::once("photonav ablate collect".to_string())
                .chain(out.iter().map(|d| d.display().to_string()))
                .chain([format!("--page {}", page.display())])
                .chain(preface.iter().map(|p| format!("--preface {}", p.display())))
                .collect::<Vec<_>>()
                .join(" ");
            let pairs: Vec<_> = out.iter().map(PathBuf::as_path).zip(&reports).collect();
            write_atomic(
                page,
                aggregate::page_markdown(&pairs, page, &command, &text).as_bytes(),
            )?;
            eprintln!("wrote {}", page.display());
        }
        return Ok(());
    }
    let (Some(grid_path), Some(out)) = (&args.grid, &args.out) else {
        bail!(
            "usage: photonav ablate --grid FILE.toml --out runs/NAME [--jobs N | --emit-slurm DIR], or photonav ablate collect runs/NAME"
        );
    };
    if args.jobs == 0 {
        bail!("--jobs 0: must be at least 1");
    }
    let p = prepare_all(grid_path, out)?;
    eprintln!(
        "{}: {} runs ({} settings × {} seeds), {} finished, {} to run",
        grid_path.display(),
        p.runs.len(),
        p.grid.settings.len(),
        p.grid.seeds.len(),
        p.finished,
        p.jobs.len()
    );
    let jobs = p.jobs;

    if let Some(dir) = &args.emit_slurm {
        let cpus = args
            .slurm_cpus
            .unwrap_or_else(|| p.runs.iter().map(|r| r.config.threads).max().unwrap_or(1));
        let res = Resources {
            time: args.slurm_time.clone(),
            cpus,
            mem: args.slurm_mem.clone(),
            partition: args.slurm_partition.clone(),
            max_running: args.slurm_max_running,
            extra: args.sbatch_option.clone(),
        };
        res.validate()?;
        return emit_slurm(dir, out, &jobs, &res);
    }

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // SIGINT/SIGTERM/SIGHUP: start no new run, stop the running ones (one SIGTERM
        // each) and wait for them; `execute` does both.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let exe = std::env::current_exe().context("cannot find the photonav executable")?;
    let outcomes = execute_with_bar(&exe, &jobs, args.jobs, &stop, args.quiet);
    // The final evaluations are left to `ablate collect`: a grid run only aggregates.
    collect(out, aggregate::FinalEvalSpec::default(), false)?;

    lab::ablation::local::summarize(&jobs, &outcomes)
}

/// Runs the jobs with a bar of finished runs (or one line per run when quiet).
fn execute_with_bar(
    exe: &Path,
    jobs: &[Job],
    parallel: usize,
    stop: &AtomicBool,
    quiet: bool,
) -> Vec<Outcome> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(jobs.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs  {elapsed}  {msg}")
            .expect("valid template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    let outcomes = execute(exe, jobs, parallel, stop, &|e| match e {
        JobEvent::Started { running, .. } => bar.set_message(running.join(", ")),
        JobEvent::Ended {
            job,
            outcome,
            secs,
            running,
        } => {
            bar.set_message(running.join(", "));
            bar.inc(1);
            let line = match outcome {
                Outcome::Finished => format!("done    {} ({secs:.0} s)", job.id),
                Outcome::Interrupted => format!(
                    "stopped {} ({secs:.0} s; rerun the same command to continue)",
                    job.id
                ),
                Outcome::Failed(why) => format!(
                    "FAILED  {} ({why}; see {})",
                    job.id,
                    job.dir.join(LOG_FILE).display()
                ),
                Outcome::NotStarted => unreachable!("an ended job has run"),
            };
            if quiet {
                eprintln!("{line}");
            } else {
                bar.println(line);
            }
        }
    });
    bar.finish_and_clear();
    outcomes
}

fn emit_slurm(dir: &Path, out: &Path, jobs: &[Job], res: &Resources) -> Result<()> {
    let workdir = std::env::current_dir().context("cannot read the working directory")?;
    let exe = std::env::current_exe().context("cannot find the photonav executable")?;
    lab::ablation::emit_slurm(dir, jobs, res, &workdir, &exe)?;
    if jobs.is_empty() {
        eprintln!(
            "every run is finished: {} is empty; aggregate with `photonav ablate collect {}`",
            dir.join(MANIFEST_FILE).display(),
            out.display()
        );
    } else {
        eprintln!(
            "wrote {} ({} runs) and {}\nsubmit: sbatch {}\nthen:   photonav ablate collect {}\n\
             (after time-outs, run this command again: the new manifest lists only unfinished \
             runs and continues started ones with --resume)",
            dir.join(MANIFEST_FILE).display(),
            jobs.len(),
            dir.join(SCRIPT_FILE).display(),
            dir.join(SCRIPT_FILE).display(),
            out.display()
        );
    }
    Ok(())
}

fn collect(
    out: &Path,
    spec: aggregate::FinalEvalSpec,
    evaluate: bool,
) -> Result<aggregate::Report> {
    let report = aggregate::collect_evaluating(out, spec, evaluate, &|id| {
        eprintln!("final evaluation of {id} ({} episodes)", spec.episodes)
    })?;
    report.write(out)?;
    let finished: usize = report.settings.iter().map(|s| s.seeds.len()).sum();
    eprintln!(
        "{finished} finished runs aggregated ({} unfinished): {}, {}, {}.png/.svg",
        report.unfinished.len(),
        out.join(MD_FILE).display(),
        out.join(CSV_FILE).display(),
        out.join(FIGURE_STEM).display()
    );
    Ok(report)
}
