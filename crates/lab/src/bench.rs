//! `photonav bench`: this machine (CPU, cores, SIMD), photonav's speed on the standard
//! workloads with the TD3 update's GFLOP/s beside plain GEMM of the same shapes, and, with
//! `--compare`, the Python baselines of `../shared/baselines/` run in the same session with
//! the ratios against issue 18's targets.
//!
//! The baselines print `key: value` lines (no JSON flag); [`parse_key_values`] reads them.

use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The machine a benchmark ran on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Machine {
    /// CPU model (`model name` of `/proc/cpuinfo`, or `"unknown"`).
    pub cpu: String,
    /// Logical cores this process may use.
    pub cores: usize,
    /// SIMD level the batch-1 kernels use (`avx512`, `avx2`, `sse2`, `neon`, `scalar`).
    pub simd: String,
    /// One-minute load average at the start (other work skews timings), if known.
    pub load_1min: Option<f64>,
}

/// The CPU model from the text of `/proc/cpuinfo`: the first `model name` (x86) or
/// `Model` / `Hardware` line (ARM boards), trimmed.
pub fn parse_cpu_model(cpuinfo: &str) -> Option<String> {
    for key in ["model name", "Model", "Hardware"] {
        for line in cpuinfo.lines() {
            if let Some((k, v)) = line.split_once(':')
                && k.trim() == key
                && !v.trim().is_empty()
            {
                return Some(v.trim().to_string());
            }
        }
    }
    None
}

/// The one-minute load average from the text of `/proc/loadavg`.
pub fn parse_loadavg(text: &str) -> Option<f64> {
    text.split_whitespace().next()?.parse().ok()
}

/// Detects this machine.
pub fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| parse_cpu_model(&t))
        .unwrap_or_else(|| "unknown".to_string());
    Machine {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        simd: nn::simd_level().name().to_string(),
        load_1min: std::fs::read_to_string("/proc/loadavg")
            .ok()
            .and_then(|t| parse_loadavg(&t)),
    }
}

/// One measured figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Figure {
    /// JSON key, e.g. `td3_updates_per_s_b64`.
    pub key: String,
    /// The value.
    pub value: f64,
    /// What was timed.
    pub what: String,
}

/// photonav's figures on this machine.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measured {
    /// Where it ran.
    pub machine: Machine,
    /// The figures, in print order.
    pub figures: Vec<Figure>,
}

impl Measured {
    /// The value of `key`, if measured.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.figures.iter().find(|f| f.key == key).map(|f| f.value)
    }
}

/// A workload and the reference it is compared with: in a round of `--compare` each group's
/// photonav figures and its baseline run back to back, seconds apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The env (against the NumPy env).
    Env,
    /// The TD3 update and the Actor (against PyTorch).
    Learner,
    /// The laser array (against scipy LSODA).
    Laser,
}

/// Every group, in the order they run.
pub const GROUPS: [Group; 3] = [Group::Env, Group::Learner, Group::Laser];

/// One group's figures (about `seconds` for the env, fixed-size blocks for the rest).
pub fn measure_group(group: Group, seconds: f64) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    let mut push = |key: &str, value: f64, what: &str| {
        figures.push(Figure {
            key: key.to_string(),
            value,
            what: what.to_string(),
        })
    };
    match group {
        Group::Env => push(
            "env_steps_per_s",
            navsim::workload::env_steps_per_s(seconds),
            "default arena, 180 rays, 4 random boxes, 2 moving discs, one core",
        ),
        Group::Learner => {
            for batch in [64, 256] {
                let ups = td3::bench::td3_updates_per_s(batch);
                let gflops = td3::bench::update_gflops(batch, ups);
                let paired = td3::bench::gemm_fraction(batch);
                push(
                    &format!("td3_updates_per_s_b{batch}"),
                    ups,
                    &format!(
                        "one TD3 update, batch {batch}, spiking Actor 24x128x128x2 + twin Critics 800x600, 2 threads"
                    ),
                );
                push(
                    &format!("td3_gflop_per_s_b{batch}"),
                    gflops,
                    "matrix-product GFLOP/s of that update (the baselines' FLOP count)",
                );
                push(
                    &format!("td3_gflop_per_s_paired_b{batch}"),
                    paired.update_gflops,
                    "the same, in the median pair of 7 run interleaved with plain gemm",
                );
                push(
                    &format!("gemm_gflop_per_s_b{batch}"),
                    paired.gemm_gflops,
                    "plain gemm on the same shapes and FLOPs, 2 threads, in that pair: the practical limit",
                );
                push(
                    &format!("td3_gemm_fraction_b{batch}"),
                    paired.fraction,
                    "TD3 update GFLOP/s / plain gemm GFLOP/s (median of the 7 pairs)",
                );
            }
            push(
                "actor_inference_us",
                snn::bench::actor_inference_us(),
                "spiking Actor on one state, T = 1, one core, batch-1 path",
            );
            push(
                "actor_act_batched_us",
                snn::bench::actor_act_batched_us(),
                "the same through the general (batched) SpikingActor::act",
            );
        }
        Group::Laser => push(
            "laser_channel_samples_per_s",
            crate::laser::laser_channel_samples_per_s()?,
            "128 lasers x 100 samples of 5 ns, 100 ps pulses, noiseless, all cores, median of 9 runs",
        ),
    }
    Ok(figures)
}

/// Runs every workload (about `seconds` for the env, fixed-size blocks for the rest).
pub fn measure(seconds: f64) -> Result<Measured> {
    let machine = machine();
    let mut figures = Vec::new();
    for g in GROUPS {
        figures.extend(measure_group(g, seconds)?);
    }
    Ok(Measured { machine, figures })
}

/// One round of `--compare`: each group's workloads, then at once its baseline (with
/// `python`, scripts in `dir`), and the ratios of the round.
pub fn compare_round(
    seconds: f64,
    python: &Path,
    dir: &Path,
) -> Result<(Measured, Baselines, Vec<Ratio>)> {
    let mut m = Measured {
        machine: machine(),
        figures: Vec::new(),
    };
    let mut b = Baselines {
        torch: BTreeMap::new(),
        numpy: BTreeMap::new(),
        lsoda: BTreeMap::new(),
    };
    for g in GROUPS {
        m.figures.extend(measure_group(g, seconds)?);
        run_baseline(g, python, dir, &mut b)?;
    }
    let r = ratios(&m, &b);
    Ok((m, b, r))
}

/// Three decimals are plenty for a speed figure.
fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// The machine as one line.
pub fn machine_line(m: &Machine) -> String {
    let load = m
        .load_1min
        .map_or(String::new(), |l| format!(", load {l:.2} at start"));
    format!("machine: {} ({} cores, {}{load})", m.cpu, m.cores, m.simd)
}

/// The text table of `photonav bench`.
pub fn render_text(m: &Measured) -> String {
    let mut s = machine_line(&m.machine) + "\n";
    for f in &m.figures {
        s += &format!("{:<30} {:>12.2}  ({})\n", f.key, f.value, f.what);
    }
    s
}

/// The JSON object of `photonav bench --json`: every figure under its key (rounded to three
/// decimals), and the machine under `machine`.
pub fn to_json(m: &Measured) -> serde_json::Value {
    let mut map = serde_json::Map::new();
    for f in &m.figures {
        map.insert(f.key.clone(), serde_json::json!(round3(f.value)));
    }
    map.insert(
        "machine".into(),
        serde_json::to_value(&m.machine).unwrap_or_default(),
    );
    serde_json::Value::Object(map)
}

/// The numeric `key: value` lines of a baseline script's output (other lines, and values
/// that are not numbers, are left out).
pub fn parse_key_values(text: &str) -> BTreeMap<String, f64> {
    text.lines()
        .filter_map(|line| {
            let (k, v) = line.split_once(':')?;
            let k = k.trim();
            if k.is_empty() || k.contains(char::is_whitespace) {
                return None;
            }
            Some((k.to_string(), v.trim().parse::<f64>().ok()?))
        })
        .collect()
}

/// The LSODA reference of the laser workload: `scripts/baselines/lsoda_array.py`, built into
/// the binary (the shared baselines hold no LSODA script) and fed to the venv's Python on
/// stdin, so `--compare` runs it from any folder.
pub const LSODA_SCRIPT: &str = include_str!("../../../scripts/baselines/lsoda_array.py");

/// Lasers of the workload the LSODA reference runs (of 128; its figure is per channel-sample,
/// and 16 keep it to a few seconds).
pub const LSODA_CHANNELS: usize = 16;

/// The Python baselines' figures from one session.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Baselines {
    /// `torch_td3_update.py` output (keys such as `batch64_updates_per_s`).
    pub torch: BTreeMap<String, f64>,
    /// `np_nav_env.py` output (`steps_per_s`, ...).
    pub numpy: BTreeMap<String, f64>,
    /// `lsoda_array.py` output (`channel_samples_per_s`, `spikes`, ...).
    pub lsoda: BTreeMap<String, f64>,
}

/// The venv's Python from `BENCHVENV` (its value passed in), with a clear error when unset
/// or not a venv.
pub fn venv_python(benchvenv: Option<&str>) -> Result<PathBuf> {
    let Some(venv) = benchvenv.filter(|v| !v.is_empty()) else {
        bail!(
            "--compare needs the baselines' venv: set BENCHVENV to it (created by \
             ../shared/baselines/setup.sh, see ../shared/baselines/README.md)"
        );
    };
    let python = Path::new(venv).join("bin/python");
    if !python.is_file() {
        bail!(
            "BENCHVENV={venv}: no {} (is the venv created? run ../shared/baselines/setup.sh)",
            python.display()
        );
    }
    Ok(python)
}

/// Runs one baseline script and parses its `key: value` output.
fn run_script(python: &Path, script: &Path, args: &[&str]) -> Result<BTreeMap<String, f64>> {
    let out = Command::new(python)
        .arg(script)
        .args(args)
        .output()
        .with_context(|| format!("cannot run {} {}", python.display(), script.display()))?;
    script_output(&script.display().to_string(), &out)
}

/// Runs a script's `text` with `python -` (the script on stdin) and parses its output.
fn run_script_text(
    python: &Path,
    name: &str,
    text: &str,
    args: &[&str],
) -> Result<BTreeMap<String, f64>> {
    let mut child = Command::new(python)
        .arg("-")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot run {} ({name})", python.display()))?;
    child
        .stdin
        .take()
        .expect("stdin is piped")
        .write_all(text.as_bytes())
        .with_context(|| format!("cannot send {name} to {}", python.display()))?;
    let out = child
        .wait_with_output()
        .with_context(|| format!("{name} did not finish"))?;
    script_output(name, &out)
}

fn script_output(name: &str, out: &Output) -> Result<BTreeMap<String, f64>> {
    if !out.status.success() {
        bail!(
            "{name} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(parse_key_values(&String::from_utf8_lossy(&out.stdout)))
}

/// Runs one group's baseline of `dir` with `python` into `into`: `torch_td3_update.py
/// --batch 256,64`, `np_nav_env.py --steps 20000`, or [`LSODA_SCRIPT`] on
/// [`LSODA_CHANNELS`] lasers. Checks that the keys the ratios need are there.
pub fn run_baseline(group: Group, python: &Path, dir: &Path, into: &mut Baselines) -> Result<()> {
    let script = |name: &str| -> Result<PathBuf> {
        let p = dir.join(name);
        if !p.is_file() {
            bail!(
                "no {} (pass the baselines folder with --baselines DIR)",
                p.display()
            );
        }
        Ok(p)
    };
    let need = |map: &BTreeMap<String, f64>, keys: &[&str], file: &str| -> Result<()> {
        match keys.iter().find(|k| !map.contains_key(**k)) {
            Some(key) => bail!("{file}: its output has no `{key}: <number>` line"),
            None => Ok(()),
        }
    };
    match group {
        Group::Learner => {
            let py = script("torch_td3_update.py")?;
            let torch = run_script(python, &py, &["--batch", "256,64"])?;
            need(
                &torch,
                &[
                    "batch64_updates_per_s",
                    "batch256_updates_per_s",
                    "actor_infer_batch1_T1_us_median",
                ],
                &py.display().to_string(),
            )?;
            into.torch = torch;
        }
        Group::Env => {
            let py = script("np_nav_env.py")?;
            let numpy = run_script(python, &py, &["--steps", "20000"])?;
            need(&numpy, &["steps_per_s"], &py.display().to_string())?;
            into.numpy = numpy;
        }
        Group::Laser => {
            let name = "scripts/baselines/lsoda_array.py";
            let args = lsoda_args(&dfbsa::ArrayConfig::default().tol);
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let lsoda = run_script_text(python, name, LSODA_SCRIPT, &args)?;
            need(&lsoda, &["channel_samples_per_s"], name)?;
            into.lsoda = lsoda;
        }
    }
    Ok(())
}

/// The LSODA reference's arguments: [`LSODA_CHANNELS`] lasers at the tolerances `tol` of
/// the array it is compared with (like with like: a looser LSODA would be faster).
pub fn lsoda_args(tol: &dfbsa::Tolerances) -> Vec<String> {
    vec![
        "--channels".into(),
        LSODA_CHANNELS.to_string(),
        "--rtol".into(),
        format!("{:e}", tol.rtol),
        "--atol-n".into(),
        format!("{:e}", tol.atol_n),
        "--atol-s".into(),
        format!("{:e}", tol.atol_s),
    ]
}

/// Checks that `dir` holds the shared baselines' scripts, so that a missing one is an error
/// before minutes of photonav's own workloads rather than after.
pub fn check_baselines(dir: &Path) -> Result<()> {
    for name in ["torch_td3_update.py", "np_nav_env.py"] {
        if !dir.join(name).is_file() {
            bail!(
                "no {} (pass the baselines folder with --baselines DIR)",
                dir.join(name).display()
            );
        }
    }
    Ok(())
}

/// Runs every baseline of `dir` with `python` ([`run_baseline`] for each group; the scripts
/// are checked to exist first).
pub fn run_baselines(python: &Path, dir: &Path) -> Result<Baselines> {
    check_baselines(dir)?;
    let mut b = Baselines {
        torch: BTreeMap::new(),
        numpy: BTreeMap::new(),
        lsoda: BTreeMap::new(),
    };
    for g in GROUPS {
        run_baseline(g, python, dir, &mut b)?;
    }
    Ok(b)
}

/// One ratio against its target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ratio {
    /// What is compared.
    pub name: String,
    /// photonav's figure.
    pub photonav: f64,
    /// The reference's figure.
    pub reference: f64,
    /// The ratio, oriented so that larger is better for photonav.
    pub ratio: f64,
    /// The target for the ratio (issue 18).
    pub target: f64,
    /// `ratio >= target`.
    pub met: bool,
    /// Units and the reference's source.
    pub note: String,
    /// The ratio of every round (one value for a single round); `ratio` is their median.
    pub per_round: Vec<f64>,
}

fn ratio(name: &str, photonav: f64, reference: f64, ratio: f64, target: f64, note: &str) -> Ratio {
    Ratio {
        name: name.to_string(),
        photonav,
        reference,
        ratio,
        target,
        met: ratio >= target,
        note: note.to_string(),
        per_round: vec![ratio],
    }
}

/// The median (the mean of the middle two for an even count); NaN for none.
fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The ratios of several rounds (each round: every workload followed at once by its
/// baseline, [`compare_round`]) as one list: each ratio, photonav's figure and the reference's are the medians
/// over the rounds, and `per_round` keeps every round's ratio.
///
/// Why rounds: this kind of shared machine drifts by up to 2× within minutes. A ratio from
/// one round can still land in two different phases; the median over rounds is what
/// repeats.
pub fn combine_rounds(rounds: &[Vec<Ratio>]) -> Vec<Ratio> {
    let Some(first) = rounds.first() else {
        return Vec::new();
    };
    first
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let pick = |f: fn(&Ratio) -> f64| -> Vec<f64> {
                rounds
                    .iter()
                    .filter_map(|round| round.get(i))
                    .map(f)
                    .collect()
            };
            let per_round = pick(|r| r.ratio);
            let ratio = median(&per_round);
            Ratio {
                name: r.name.clone(),
                photonav: median(&pick(|r| r.photonav)),
                reference: median(&pick(|r| r.reference)),
                ratio,
                target: r.target,
                met: ratio >= r.target,
                note: r.note.clone(),
                per_round,
            }
        })
        .collect()
}

/// The ratios of issue 18 from photonav's figures and the baselines'.
pub fn ratios(m: &Measured, b: &Baselines) -> Vec<Ratio> {
    let get = |k: &str| m.get(k).unwrap_or(f64::NAN);
    let torch = |k: &str| b.torch.get(k).copied().unwrap_or(f64::NAN);
    let mut out = Vec::new();
    let (ours, theirs) = (
        get("actor_inference_us"),
        torch("actor_infer_batch1_T1_us_median"),
    );
    out.push(ratio(
        "Actor inference, one state (µs; PyTorch / photonav)",
        ours,
        theirs,
        theirs / ours,
        30.0,
        "PyTorch median of single-state calls",
    ));
    for batch in [64, 256] {
        let (ours, theirs) = (
            get(&format!("td3_updates_per_s_b{batch}")),
            torch(&format!("batch{batch}_updates_per_s")),
        );
        out.push(ratio(
            &format!("TD3 updates/s, batch {batch}"),
            ours,
            theirs,
            ours / theirs,
            2.5,
            "PyTorch CPU, 2 threads",
        ));
    }
    for batch in [64, 256] {
        let (ours, limit) = (
            get(&format!("td3_gflop_per_s_paired_b{batch}")),
            get(&format!("gemm_gflop_per_s_b{batch}")),
        );
        out.push(ratio(
            &format!("TD3 GFLOP/s / plain gemm GFLOP/s, batch {batch}"),
            ours,
            limit,
            ours / limit,
            0.70,
            "plain gemm of the same shapes, interleaved with the update",
        ));
    }
    let theirs = b.numpy.get("steps_per_s").copied().unwrap_or(f64::NAN);
    let ours = get("env_steps_per_s");
    out.push(ratio(
        "env steps/s (arena, 180 rays)",
        ours,
        theirs,
        ours / theirs,
        100.0,
        "NumPy env, 1 thread",
    ));
    let ours = get("laser_channel_samples_per_s");
    let theirs = b
        .lsoda
        .get("channel_samples_per_s")
        .copied()
        .unwrap_or(f64::NAN);
    out.push(ratio(
        "laser channel-samples/s",
        ours,
        theirs,
        ours / theirs,
        1000.0,
        "scipy LSODA at photonav's tolerances, every core",
    ));
    out
}

/// The text table of `photonav bench --compare`.
pub fn render_ratios(ratios: &[Ratio]) -> String {
    let mut s = format!(
        "{:<52} {:>12} {:>12} {:>9} {:>15} {:>8}  {}\n",
        "ratio", "photonav", "reference", "ratio", "rounds", "target", "met"
    );
    for r in ratios {
        let lo = r.per_round.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = r
            .per_round
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let spread = if r.per_round.len() > 1 {
            format!("{lo:.2}-{hi:.2}")
        } else {
            "-".to_string()
        };
        s += &format!(
            "{:<52} {:>12.2} {:>12.2} {:>8.2}x {:>15} {:>7.2}x  {}  ({})\n",
            r.name,
            r.photonav,
            r.reference,
            r.ratio,
            spread,
            r.target,
            if r.met { "yes" } else { "NO" },
            r.note
        );
    }
    s
}

/// The JSON of `photonav bench --compare --json` over its rounds: the first round's
/// [`to_json`] object (machine and figures), `ratios` combined by [`combine_rounds`], and
/// `rounds`, every round's figures, baselines and ratios.
pub fn compare_json(rounds: &[(Measured, Baselines, Vec<Ratio>)]) -> serde_json::Value {
    let combined = combine_rounds(&rounds.iter().map(|r| r.2.clone()).collect::<Vec<_>>());
    let mut v = rounds
        .first()
        .map_or(serde_json::json!({}), |r| to_json(&r.0));
    if let serde_json::Value::Object(map) = &mut v {
        let each: Vec<serde_json::Value> = rounds
            .iter()
            .map(|(m, b, r)| {
                let mut one = to_json(m);
                if let serde_json::Value::Object(o) = &mut one {
                    o.remove("machine");
                    o.insert(
                        "baselines".into(),
                        serde_json::to_value(b).unwrap_or_default(),
                    );
                    o.insert("ratios".into(), serde_json::to_value(r).unwrap_or_default());
                }
                one
            })
            .collect();
        map.insert("rounds".into(), serde_json::Value::Array(each));
        map.insert(
            "ratios".into(),
            serde_json::to_value(&combined).unwrap_or_default(),
        );
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The LSODA reference runs at the array's own tolerances: passed explicitly, and the
    /// script's defaults (what a reader running it by hand gets) are the same numbers.
    #[test]
    fn lsoda_runs_at_the_arrays_tolerances() {
        let tol = dfbsa::ArrayConfig::default().tol;
        let args = lsoda_args(&tol);
        let value = |flag: &str| -> f64 {
            let i = args.iter().position(|a| a == flag).unwrap();
            args[i + 1].parse().unwrap()
        };
        assert_eq!(value("--channels"), LSODA_CHANNELS as f64);
        assert_eq!(value("--rtol"), tol.rtol);
        assert_eq!(value("--atol-n"), tol.atol_n);
        assert_eq!(value("--atol-s"), tol.atol_s);
        let default_of = |flag: &str| -> f64 {
            let line = LSODA_SCRIPT
                .lines()
                .find(|l| l.contains(&format!("\"{flag}\"")))
                .unwrap();
            let rest = &line[line.find("default=").unwrap() + "default=".len()..];
            rest[..rest.find(',').unwrap()].parse().unwrap()
        };
        assert_eq!(default_of("--rtol"), tol.rtol);
        assert_eq!(default_of("--atol-n"), tol.atol_n);
        assert_eq!(default_of("--atol-s"), tol.atol_s);
    }

    /// The lines torch_td3_update.py prints (format of its `main`).
    const TORCH_OUT: &str = "loadavg_1min_at_start: 0.35\ntorch_version: 2.15.0+cu130\nthreads: 2\n\
        T: 1\nupdates_timed: 300\nbatch256_updates_per_s: 37.30\nbatch256_ms_per_update: 26.810\n\
        batch256_gflop_per_update: 2.4621\nbatch256_gflop_per_s: 91.84\nbatch64_updates_per_s: 87.70\n\
        batch64_ms_per_update: 11.403\nbatch64_gflop_per_update: 0.6155\nbatch64_gflop_per_s: 53.98\n\
        actor_infer_batch1_T1_us_median: 75.60\nactor_infer_batch1_T1_us_p10: 70.10\n\
        actor_infer_batch1_T1_us_p90: 90.00\n";

    #[test]
    fn parses_the_torch_baseline_output() {
        let kv = parse_key_values(TORCH_OUT);
        assert_eq!(kv["batch64_updates_per_s"], 87.7);
        assert_eq!(kv["batch256_updates_per_s"], 37.3);
        assert_eq!(kv["actor_infer_batch1_T1_us_median"], 75.6);
        assert_eq!(kv["T"], 1.0);
        // A version string is not a number: left out, not misread.
        assert!(!kv.contains_key("torch_version"));
        assert_eq!(kv.len(), 15);
    }

    #[test]
    fn parses_the_numpy_baseline_output_and_skips_noise() {
        let text = "Warning: something odd: here\nsteps: 20000\nobs_checksum_sha256: 3fa2\n\
            obs_checksum_sum: 1.234567890e+05\nsteps_per_s: 2345.6\n";
        let kv = parse_key_values(text);
        assert_eq!(kv["steps_per_s"], 2345.6);
        assert_eq!(kv["obs_checksum_sum"], 123456.789);
        assert!(!kv.contains_key("obs_checksum_sha256") && !kv.contains_key("Warning"));
    }

    #[test]
    fn reads_the_cpu_model_and_load() {
        let x86 = "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel\t\t: 85\n\
            model name\t: Intel(R) Xeon(R) Processor @ 2.00GHz\nflags\t\t: fpu avx2\n";
        assert_eq!(
            parse_cpu_model(x86).as_deref(),
            Some("Intel(R) Xeon(R) Processor @ 2.00GHz")
        );
        let arm =
            "processor\t: 0\nBogoMIPS\t: 108.00\nCPU part\t: 0xd0c\nModel\t\t: Raspberry Pi 5\n";
        assert_eq!(parse_cpu_model(arm).as_deref(), Some("Raspberry Pi 5"));
        assert_eq!(parse_cpu_model("processor : 0\n"), None);
        assert_eq!(parse_loadavg("2.83 0.90 0.33 3/210 1234\n"), Some(2.83));
    }

    #[test]
    fn ratios_are_oriented_and_checked_against_targets() {
        let fig = |key: &str, value: f64| Figure {
            key: key.into(),
            value,
            what: String::new(),
        };
        let m = Measured {
            machine: machine(),
            figures: vec![
                fig("actor_inference_us", 2.0),
                fig("td3_updates_per_s_b64", 200.0),
                fig("td3_updates_per_s_b256", 60.0),
                fig("td3_gflop_per_s_paired_b64", 70.0),
                fig("gemm_gflop_per_s_b64", 100.0),
                fig("td3_gflop_per_s_paired_b256", 50.0),
                fig("gemm_gflop_per_s_b256", 100.0),
                fig("env_steps_per_s", 300_000.0),
                fig("laser_channel_samples_per_s", 15_800.0),
            ],
        };
        let b = Baselines {
            torch: parse_key_values(TORCH_OUT),
            numpy: parse_key_values("steps_per_s: 2000\n"),
            lsoda: parse_key_values("spikes: 809\nchannel_samples_per_s: 158\n"),
        };
        let r = ratios(&m, &b);
        let got: Vec<(f64, bool)> = r
            .iter()
            .map(|r| ((r.ratio * 1e4).round() / 1e4, r.met))
            .collect();
        assert_eq!(
            got,
            vec![
                (37.8, true),    // 75.6 / 2.0
                (2.2805, false), // 200 / 87.7
                (1.6086, false), // 60 / 37.3
                (0.7, true),     // exactly at the target
                (0.5, false),
                (150.0, true),
                (100.0, false), // 15,800 / 158
            ]
        );
        assert!(render_ratios(&r).contains("NO"));
    }

    #[test]
    fn rounds_combine_into_medians() {
        let r = |ratio: f64, ours: f64, theirs: f64| {
            vec![super::ratio("x", ours, theirs, ratio, 2.5, "")]
        };
        // Three rounds: the medians are 2.6 (ratio), 260 (ours) and 100 (reference), though
        // no single round has all three.
        let c = combine_rounds(&[
            r(2.0, 200.0, 100.0),
            r(2.6, 260.0, 100.0),
            r(3.0, 330.0, 110.0),
        ]);
        assert_eq!(c.len(), 1);
        assert_eq!(
            (c[0].ratio, c[0].photonav, c[0].reference),
            (2.6, 260.0, 100.0)
        );
        assert_eq!(c[0].per_round, vec![2.0, 2.6, 3.0]);
        assert!(c[0].met);
        // Two rounds: the mean of the two; one round below the target is not enough to miss.
        let c = combine_rounds(&[r(2.4, 1.0, 1.0), r(2.7, 1.0, 1.0)]);
        assert!((c[0].ratio - 2.55).abs() < 1e-12 && c[0].met);
        assert!(render_ratios(&c).contains("2.40-2.70"));
        assert!(combine_rounds(&[]).is_empty());
    }

    #[test]
    fn missing_venv_is_a_clear_error() {
        let e = venv_python(None).unwrap_err().to_string();
        assert!(e.contains("BENCHVENV"), "{e}");
        let e = venv_python(Some("/nonexistent/venv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/venv/bin/python"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = run_baselines(Path::new("/bin/true"), dir.path())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("torch_td3_update.py") && e.contains("--baselines"),
            "{e}"
        );
    }

    /// The LSODA reference integrates the same workload: on the first 20 samples of two
    /// lasers it counts the spikes the array counts. Needs the baselines' venv:
    /// `BENCHVENV=~/benchvenv cargo test -p lab --lib -- --ignored lsoda`.
    #[test]
    #[ignore]
    fn lsoda_reference_counts_the_array_spikes() {
        use dfbsa::array::standard_workload;
        use dfbsa::{ArrayConfig, DeviceParams, LaserArray, Record};
        let python = venv_python(std::env::var("BENCHVENV").ok().as_deref()).unwrap();
        let out = run_script_text(
            &python,
            "lsoda_array.py",
            LSODA_SCRIPT,
            &["--channels", "2", "--samples", "20"],
        )
        .unwrap();
        let array = LaserArray::new(&DeviceParams::default(), ArrayConfig::default()).unwrap();
        let run = array
            .run(&standard_workload(128, 20, 1.0), Record::None)
            .unwrap();
        let ours: u32 = run.spikes.iter().map(|row| row[0] + row[1]).sum();
        assert!(ours > 5, "{ours}");
        assert_eq!(out["spikes"], f64::from(ours), "{out:?}");
    }
}
