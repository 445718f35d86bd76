//! Runs jobs as `photonav train` child processes, a few at a time, on this machine.

use super::{Job, LOG_FILE, RunState, run_state, train_args};
use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// How a job ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The run is finished.
    Finished,
    /// It stopped early but cleanly (Ctrl-C): `--resume` continues it.
    Interrupted,
    /// The process failed (exit status or spawn error, as text).
    Failed(String),
    /// Never started because of Ctrl-C.
    NotStarted,
}

/// What happened to a job, for a progress display.
#[derive(Debug)]
pub enum JobEvent<'a> {
    /// A job started; `running` lists every job now running.
    Started {
        /// The job.
        job: &'a Job,
        /// Ids of the running jobs.
        running: Vec<String>,
    },
    /// A job ended.
    Ended {
        /// The job.
        job: &'a Job,
        /// How it ended.
        outcome: &'a Outcome,
        /// Its wall time, s.
        secs: f64,
        /// Ids of the jobs still running.
        running: Vec<String>,
    },
}

/// `Ok` when every job finished; otherwise an error listing the failed runs (with their
/// logs) or counting the unfinished ones, which the same command continues.
pub fn summarize(jobs: &[Job], outcomes: &[Outcome]) -> Result<()> {
    let failed: Vec<String> = jobs
        .iter()
        .zip(outcomes)
        .filter_map(|(j, o)| match o {
            Outcome::Failed(why) => Some(format!(
                "  {} ({why}; log {})",
                j.id,
                j.dir.join(LOG_FILE).display()
            )),
            _ => None,
        })
        .collect();
    let pending = outcomes
        .iter()
        .filter(|o| matches!(o, Outcome::Interrupted | Outcome::NotStarted))
        .count();
    if !failed.is_empty() {
        anyhow::bail!("{} runs failed:\n{}", failed.len(), failed.join("\n"));
    }
    if pending > 0 {
        anyhow::bail!(
            "stopped with {pending} runs unfinished: rerun the same command to continue them"
        );
    }
    Ok(())
}

/// Runs `jobs` with `exe train …`, `parallel` at a time, each logging to its `train.log`;
/// one failure does not stop the others. Once `stop` is set no new job starts, and each
/// running child gets one SIGTERM and is waited for (it exits with its last epoch saved).
/// `on` hears of every start and end (from the worker threads).
pub fn execute(
    exe: &Path,
    jobs: &[Job],
    parallel: usize,
    stop: &AtomicBool,
    on: &(dyn Fn(JobEvent) + Sync),
) -> Vec<Outcome> {
    let next = AtomicUsize::new(0);
    let outcomes = Mutex::new(vec![Outcome::NotStarted; jobs.len()]);
    let running: Mutex<Vec<String>> = Mutex::default();
    std::thread::scope(|scope| {
        for _ in 0..parallel.clamp(1, jobs.len().max(1)) {
            scope.spawn(|| {
                loop {
                    if stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(i) else { break };
                    let now = {
                        let mut r = running.lock().unwrap();
                        r.push(job.id.clone());
                        r.clone()
                    };
                    on(JobEvent::Started { job, running: now });
                    let t0 = Instant::now();
                    let outcome = run_one(exe, job, stop);
                    let now = {
                        let mut r = running.lock().unwrap();
                        r.retain(|x| *x != job.id);
                        r.clone()
                    };
                    on(JobEvent::Ended {
                        job,
                        outcome: &outcome,
                        secs: t0.elapsed().as_secs_f64(),
                        running: now,
                    });
                    outcomes.lock().unwrap()[i] = outcome;
                }
            });
        }
    });
    outcomes.into_inner().unwrap()
}

fn run_one(exe: &Path, job: &Job, stop: &AtomicBool) -> Outcome {
    match spawn_and_wait(exe, job, stop) {
        Err(e) => Outcome::Failed(format!("{e:#}")),
        Ok(status) if !status.success() => Outcome::Failed(format!("train exited with {status}")),
        Ok(_) => match run_state(&job.dir, job.total_steps) {
            RunState::Finished => Outcome::Finished,
            _ => Outcome::Interrupted,
        },
    }
}

fn spawn_and_wait(exe: &Path, job: &Job, stop: &AtomicBool) -> Result<std::process::ExitStatus> {
    let log_path = job.dir.join(LOG_FILE);
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .with_context(|| format!("cannot open {}", log_path.display()))?;
    let args = train_args(&job.dir, job.state);
    writeln!(
        log,
        "=== photonav ablate: {} {}",
        exe.display(),
        args.iter()
            .map(|a| a.to_string_lossy())
            .collect::<Vec<_>>()
            .join(" ")
    )?;
    let err = log.try_clone()?;
    let mut cmd = Command::new(exe);
    cmd.args(&args).stdin(Stdio::null()).stdout(log).stderr(err);
    // Its own process group: a terminal's Ctrl-C reaches ablate only, which then sends each
    // child exactly one SIGTERM (a second signal would make `train` exit at once).
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    let mut told = false;
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(status);
        }
        if stop.load(Ordering::SeqCst) && !told {
            terminate(&mut child);
            told = true;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// Asks `child` to stop cleanly (SIGTERM: it finishes its step and exits with its last
/// epoch saved); where there are no signals, kills it.
fn terminate(child: &mut std::process::Child) {
    #[cfg(unix)]
    {
        use nix::sys::signal::{Signal, kill};
        use nix::unistd::Pid;
        if let Ok(pid) = i32::try_from(child.id()) {
            let _ = kill(Pid::from_raw(pid), Signal::SIGTERM);
            return;
        }
    }
    let _ = child.kill();
}
