//! `photonav ablate` end to end on a tiny grid: expansion, parallel runs, skip and resume,
//! aggregation of hand-made metrics, the Slurm manifest and script run locally, bad grids.

mod common;

use common::{EXE, ROOT, photonav};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn fails(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "succeeded: {e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Two settings × two seeds of a few hundred steps each (seconds per run).
const TINY: &str = r#"
seeds = [0, 1]
[overrides]
scenario = "scenarios/empty.toml"
total_steps = 300
learning_starts = 100
batch_size = 16
eval_every = 100
eval_episodes = 2
critic_hidden = [32, 24]
threads = 1
[[setting]]
name = "h16-T1"
actor_h1 = 16
actor_h2 = 16
[[setting]]
name = "h8-T2"
label = "8×8, T = 2"
actor_h1 = 8
actor_h2 = 8
snn_steps = 2
constrained = false
paper = { avg_reward = 58.22, avg_reward_std = 17.29, success_rate = 0.80, success_rate_std = 0.083 }
"#;

fn write_grid(dir: &Path, text: &str) -> PathBuf {
    let g = dir.join("grid.toml");
    std::fs::write(&g, text).unwrap();
    g
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// CSV cells of one line (double-quoted cells may hold commas and `""`).
fn cells(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A CSV file as one map (column → cell) per row.
fn csv(p: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = read(p);
    let mut lines = text.lines();
    let head = cells(lines.next().unwrap());
    lines
        .map(|l| {
            let row = cells(l);
            assert_eq!(row.len(), head.len(), "{l}");
            head.iter().cloned().zip(row).collect()
        })
        .collect()
}

/// In the order the grid expands: seed by seed.
const RUNS: [&str; 4] = [
    "h16-T1/seed-0",
    "h8-T2/seed-0",
    "h16-T1/seed-1",
    "h8-T2/seed-1",
];

#[test]
fn runs_in_parallel_skips_finished_resumes_started() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(dir.path(), TINY);
    let out = dir.path().join("abl");
    let args = [
        "ablate",
        "--grid",
        s(&grid),
        "--out",
        s(&out),
        "--jobs",
        "2",
        "--quiet",
    ];
    let e = ok(&photonav(&args));
    assert!(
        e.contains("4 runs (2 settings × 2 seeds), 0 finished, 4 to run"),
        "{e}"
    );
    for r in RUNS {
        let d = out.join(r);
        let cfg = read(&d.join("config.toml"));
        let seed = r.ends_with('1') as u64;
        assert!(cfg.contains(&format!("seed = {seed}\n")), "{r}: {cfg}");
        assert!(cfg.contains("total_steps = 300\n"));
        assert_eq!(read(&d.join("metrics.csv")).lines().count(), 4, "{r}");
        let summary = read(&d.join("summary.json"));
        assert!(summary.contains("\"interrupted\": false"));
        // It names the box: the same seed repeats its bits only on the same SIMD level.
        assert!(
            ["avx512", "avx2", "sse2", "neon", "scalar"]
                .iter()
                .any(|l| summary.contains(&format!(" cores, {l})\""))),
            "{summary}"
        );
        assert!(read(&d.join("train.log")).contains("=== photonav ablate:"));
    }
    assert!(read(&out.join("h8-T2/seed-0/config.toml")).contains("snn_steps = 2\n"));
    for f in [
        "ablation.md",
        "ablation.csv",
        "ablation-seeds.csv",
        "ablation.png",
        "ablation.svg",
        "plan.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let rows = csv(&out.join("ablation.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (
            rows[0]["setting"].as_str(),
            rows[0]["seeds_finished"].as_str()
        ),
        ("h16-T1", "2")
    );
    assert_eq!(
        (
            rows[1]["label"].as_str(),
            rows[1]["paper_success_mean"].as_str()
        ),
        ("8×8, T = 2", "0.8")
    );
    assert_eq!(rows[1]["tail_epochs"], "2"); // ceil(0.2 × 3) = 1 epoch per seed, 2 seeds.
    let md = read(&out.join("ablation.md"));
    assert!(
        md.contains("| 8×8, T = 2 |")
            && md.contains("58.22 ± 17.29")
            && md.contains("80.0% ± 8.3%"),
        "{md}"
    );

    // Everything finished: a rerun trains nothing and leaves the metrics alone.
    let before: Vec<String> = RUNS
        .iter()
        .map(|r| read(&out.join(r).join("metrics.csv")))
        .collect();
    let e = ok(&photonav(&args));
    assert!(e.contains("4 finished, 0 to run"), "{e}");
    let after: Vec<String> = RUNS
        .iter()
        .map(|r| read(&out.join(r).join("metrics.csv")))
        .collect();
    assert_eq!(before, after);

    // A run killed after its first epoch (metrics + checkpoint, no summary) is resumed;
    // a run killed before its first epoch starts again.
    let killed = out.join(RUNS[1]);
    let m = read(&killed.join("metrics.csv"));
    let first_two: Vec<&str> = m.lines().take(2).collect();
    std::fs::write(killed.join("metrics.csv"), first_two.join("\n") + "\n").unwrap();
    std::fs::remove_file(killed.join("summary.json")).unwrap();
    let early = out.join(RUNS[2]);
    for f in ["metrics.csv", "checkpoint.safetensors", "summary.json"] {
        std::fs::remove_file(early.join(f)).unwrap();
    }
    let e = ok(&photonav(&args));
    assert!(e.contains("2 finished, 2 to run"), "{e}");
    let log = read(&killed.join("train.log"));
    assert!(
        log.lines()
            .rfind(|l| l.starts_with("==="))
            .unwrap()
            .contains("train --resume --out"),
        "{log}"
    );
    assert!(
        read(&killed.join("metrics.csv"))
            .lines()
            .last()
            .unwrap()
            .starts_with("3,300,")
    );
    let log = read(&early.join("train.log"));
    assert!(
        log.lines()
            .rfind(|l| l.starts_with("==="))
            .unwrap()
            .contains("train --config"),
        "{log}"
    );
    assert_eq!(read(&early.join("metrics.csv")).lines().count(), 4);

    // Growing total_steps extends every run (resumed from its checkpoint)…
    let longer = write_grid(
        dir.path(),
        &TINY.replace("total_steps = 300", "total_steps = 400"),
    );
    let e = ok(&photonav(&[
        "ablate",
        "--grid",
        s(&longer),
        "--out",
        s(&out),
        "--jobs",
        "2",
        "--quiet",
    ]));
    assert!(e.contains("0 finished, 4 to run"), "{e}");
    for r in RUNS {
        let m = read(&out.join(r).join("metrics.csv"));
        assert!(m.lines().last().unwrap().starts_with("4,400,"), "{r}: {m}");
        assert!(read(&out.join(r).join("config.toml")).contains("total_steps = 400\n"));
    }
    // …while changing anything else under a started run is refused, naming the key.
    let e = fails(&photonav(&[
        "ablate",
        "--grid",
        s(&write_grid(
            dir.path(),
            &TINY
                .replace("total_steps = 300", "total_steps = 400")
                .replace("actor_h1 = 16", "actor_h1 = 12"),
        )),
        "--out",
        s(&out),
        "--quiet",
    ]));
    assert!(e.contains("h16-T1/seed-0") && e.contains("actor_h1"), "{e}");

    // `collect` evaluates each finished run's final Actor once and keeps it.
    let e = ok(&photonav(&[
        "ablate",
        "collect",
        s(&out),
        "--eval-episodes",
        "3",
    ]));
    assert_eq!(e.matches("final evaluation of").count(), 4, "{e}");
    let fe: serde_json::Value =
        serde_json::from_str(&read(&out.join("h8-T2/seed-1/final-eval.json"))).unwrap();
    assert_eq!(fe["spec"]["episodes"], 3);
    assert_eq!(fe["summary"]["episodes"], 3);
    let rows = csv(&out.join("ablation.csv"));
    assert!(rows.iter().all(|r| r["final_seeds"] == "2"), "{rows:?}");
    let again = ok(&photonav(&[
        "ablate",
        "collect",
        s(&out),
        "--eval-episodes",
        "3",
    ]));
    assert!(!again.contains("final evaluation of"), "{again}");
    // Another episode count is another evaluation; --no-eval runs none.
    let none = ok(&photonav(&[
        "ablate",
        "collect",
        s(&out),
        "--eval-episodes",
        "4",
        "--no-eval",
    ]));
    assert!(!none.contains("final evaluation of"), "{none}");
    assert!(
        csv(&out.join("ablation.csv"))
            .iter()
            .all(|r| r["final_seeds"] == "0")
    );
}

#[test]
fn one_failing_run_does_not_stop_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken-scenario.toml");
    std::fs::write(&bad, "[world]\nwidth = \"wide\"\n").unwrap();
    let text = TINY.replace("seeds = [0, 1]", "seeds = [0]").replace(
        "[[setting]]\nname = \"h8-T2\"",
        &format!(
            "[[setting]]\nname = \"broken\"\nscenario = {:?}\n[[setting]]\nname = \"h8-T2\"",
            s(&bad)
        ),
    );
    let grid = write_grid(dir.path(), &text);
    let out = dir.path().join("abl");
    let e = fails(&photonav(&[
        "ablate",
        "--grid",
        s(&grid),
        "--out",
        s(&out),
        "--quiet",
    ]));
    assert!(
        e.contains("1 runs failed") && e.contains("broken/seed-0") && e.contains("train.log"),
        "{e}"
    );
    assert!(read(&out.join("broken/seed-0/train.log")).contains("broken-scenario.toml"));
    let rows = csv(&out.join("ablation.csv"));
    let finished: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r["setting"].as_str(), r["seeds_finished"].as_str()))
        .collect();
    assert_eq!(finished, [("h16-T1", "1"), ("broken", "0"), ("h8-T2", "1")]);
}

/// Hand-made metrics: the aggregate is checked against numbers worked out by hand.
#[test]
fn collect_aggregates_last_20_percent_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(dir.path(), TINY);
    let out = dir.path().join("abl");
    // --emit-slurm expands and writes configs and plan.json without training.
    ok(&photonav(&[
        "ablate",
        "--grid",
        s(&grid),
        "--out",
        s(&out),
        "--emit-slurm",
        s(&dir.path().join("slurm")),
    ]));
    let finish = |run: &str, success: &[f64], reward: &[f64]| {
        let d = out.join(run);
        let n = success.len();
        let mut m = String::from("epoch,env_steps,avg_reward,success_rate\n");
        for k in 0..n {
            m += &format!(
                "{},{},{},{}\n",
                k + 1,
                300 * (k + 1) / n,
                reward[k],
                success[k]
            );
        }
        std::fs::write(d.join("metrics.csv"), m).unwrap();
        std::fs::write(d.join("checkpoint.safetensors"), "x").unwrap();
        std::fs::write(d.join("summary.json"), "{\"interrupted\": false}").unwrap();
    };
    // Seed 0: 10 epochs, tail 2 → success [0.4, 0.6], reward [10, 20]: means 0.5, 15.
    // Seed 1: 5 epochs, tail 1 → success [0.2], reward [40]: means 0.2, 40.
    finish(
        "h16-T1/seed-0",
        &[0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.4, 0.6],
        &[
            -99.0, -99.0, -99.0, -99.0, -99.0, -99.0, -99.0, -99.0, 10.0, 20.0,
        ],
    );
    finish(
        "h16-T1/seed-1",
        &[1.0, 1.0, 1.0, 1.0, 0.2],
        &[0.0, 0.0, 0.0, 0.0, 40.0],
    );
    // h8-T2: seed 0 got one epoch of three (no summary), seed 1 nothing.
    let d = out.join("h8-T2/seed-0");
    std::fs::write(
        d.join("metrics.csv"),
        "epoch,env_steps,avg_reward,success_rate\n1,100,5,1\n",
    )
    .unwrap();
    std::fs::write(d.join("checkpoint.safetensors"), "x").unwrap();

    ok(&photonav(&["ablate", "collect", s(&out)]));
    let rows = csv(&out.join("ablation.csv"));
    let get = |r: usize, k: &str| -> f64 {
        rows[r][k]
            .parse()
            .unwrap_or_else(|_| panic!("{k}: {:?}", rows[r][k]))
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    // Success: mean of means 0.35; pooled [0.4, 0.6, 0.2] → std 0.2; seeds [0.5, 0.2] → √0.045.
    assert!(close(get(0, "success_mean"), 0.35));
    assert!(close(get(0, "success_pooled_std"), 0.2));
    assert!(close(get(0, "success_seed_std"), 0.045f64.sqrt()));
    // Reward: means 15 and 40 → 27.5; pooled [10, 20, 40]: mean 70/3, std √(700/3 /… ) by hand:
    // deviations −13.33, −3.33, 16.67 → squares 177.78 + 11.11 + 277.78 = 466.67 → /2 → √233.33.
    assert!(close(get(0, "reward_mean"), 27.5));
    assert!(close(get(0, "reward_pooled_std"), (700.0f64 / 3.0).sqrt()));
    assert!(close(get(0, "reward_seed_std"), (312.5f64).sqrt()));
    assert_eq!(
        (
            rows[0]["seeds_finished"].as_str(),
            rows[0]["tail_epochs"].as_str()
        ),
        ("2", "3")
    );
    assert_eq!(
        (
            rows[1]["seeds_finished"].as_str(),
            rows[1]["reward_mean"].as_str()
        ),
        ("0", "")
    );
    // Two per-seed means 0.5 and 0.2: too few for an interval (three at least: with two, a
    // resample's mean is 0.2, 0.35 or 0.5 and the "interval" would be the seeds' range).
    // Both seeds first reach 80% at their first epoch (env steps 30 and 60); no model
    // files, so no final evaluation.
    assert_eq!(
        (
            rows[0]["success_ci_lo"].as_str(),
            rows[0]["success_ci_hi"].as_str()
        ),
        ("", "")
    );
    assert_eq!(rows[0]["reach80_seeds"], "2");
    assert!(close(get(0, "reach80_env_steps_mean"), 45.0));
    assert_eq!(rows[0]["final_seeds"], "0");
    let md = read(&out.join("ablation.md"));
    assert!(
        md.contains("35.0% (2 seeds, too few for an interval)"),
        "{md}"
    );
    assert!(md.contains("35.0% ± 20.0% (seeds ± 21.2%)"), "{md}");
    assert!(md.contains("27.50 ± 15.28 (seeds ± 17.68)"), "{md}");
    assert!(
        md.contains("`h8-T2/seed-0`: started: 100 of 300 steps"),
        "{md}"
    );
    assert!(md.contains("`h8-T2/seed-1`: not started"), "{md}");
    let seeds = read(&out.join("ablation-seeds.csv"));
    assert!(seeds.contains("\nh16-T1,0,10,2,300,0,15,"), "{seeds}");
    assert!(out.join("ablation.png").is_file() && out.join("ablation.svg").is_file());

    // One page for several folders: the preface under the title, each grid a section with
    // its headings one level down and its links relative to the page, and of the unfinished
    // runs only the missing seeds (a run in progress elsewhere does not change the page).
    let preface = dir.path().join("preface.md");
    std::fs::write(&preface, "Why these grids.\n").unwrap();
    let page = dir.path().join("page.md");
    ok(&photonav(&[
        "ablate",
        "collect",
        s(&out),
        "--page",
        s(&page),
        "--preface",
        s(&preface),
    ]));
    let p = read(&page);
    assert!(
        p.starts_with("# The paper's Table 2, rerun\n\nWhy these grids.\n"),
        "{p}"
    );
    assert!(
        p.contains("](abl/ablation.md)") && p.contains("](abl/ablation.png)"),
        "{p}"
    );
    assert!(p.contains("\n### Intervals, speed and firing\n"), "{p}");
    assert!(
        p.contains("35.0% (2 seeds, too few for an interval)"),
        "{p}"
    );
    assert!(p.contains("\n- 8×8, T = 2: seeds 0, 1\n"), "{p}");
    assert!(!p.contains("started: 100"), "{p}");
    let e = fails(&photonav(&[
        "ablate",
        "collect",
        s(&out),
        "--preface",
        s(&preface),
    ]));
    assert!(e.contains("--page"), "{e}");
}

#[test]
fn slurm_script_and_manifest_lines_run_here() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(dir.path(), TINY);
    let out = dir.path().join("abl");
    let slurm = dir.path().join("slurm");
    let emit = [
        "ablate",
        "--grid",
        s(&grid),
        "--out",
        s(&out),
        "--emit-slurm",
        s(&slurm),
        "--slurm-time",
        "00:20:00",
        "--slurm-mem",
        "2G",
        "--slurm-partition",
        "debug",
        "--sbatch-option=--account=lab",
    ];
    ok(&photonav(&emit));
    let manifest = read(&slurm.join("manifest.txt"));
    let lines: Vec<&str> = manifest.lines().collect();
    assert_eq!(lines.len(), 4);
    for (l, r) in lines.iter().zip(RUNS) {
        let d = out.join(r);
        assert_eq!(
            *l,
            format!(
                "photonav train --config {}/config.toml --out {} --quiet",
                d.display(),
                d.display()
            )
        );
        assert!(d.join("config.toml").is_file());
    }
    let script = read(&slurm.join("ablation.sbatch"));
    let directive = |k: &str| -> String {
        script
            .lines()
            .find_map(|l| l.strip_prefix(&format!("#SBATCH --{k}=")))
            .unwrap_or_else(|| panic!("{k}: {script}"))
            .to_string()
    };
    assert_eq!(directive("array"), format!("0-{}", lines.len() - 1));
    assert_eq!(directive("time"), "00:20:00");
    assert_eq!(directive("cpus-per-task"), "1"); // the runs' `threads`
    assert_eq!(directive("mem"), "2G");
    assert_eq!(directive("partition"), "debug");
    assert_eq!(directive("account"), "lab");
    assert!(script.contains("cmd=$(sed -n \"$((SLURM_ARRAY_TASK_ID+1))p\""));
    assert!(slurm.join("logs").is_dir());

    // Lines 1 and 2 as they stand, with `photonav` on PATH.
    let bin = Path::new(EXE).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for l in &lines[..2] {
        let o = Command::new("bash")
            .arg("-c")
            .arg(l)
            .env("PATH", &path)
            .current_dir(ROOT)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{l}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Emitting again lists only the two unfinished runs; the script runs them as tasks 0, 1.
    ok(&photonav(&emit));
    let manifest = read(&slurm.join("manifest.txt"));
    assert_eq!(manifest.lines().collect::<Vec<_>>(), &lines[2..]);
    let script = read(&slurm.join("ablation.sbatch"));
    assert!(script.contains("#SBATCH --array=0-1\n"));
    for task in ["0", "1"] {
        let o = Command::new("bash")
            .arg(slurm.join("ablation.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", task)
            .env("PHOTONAV", EXE)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "task {task}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Past the end of the manifest: a clear failure.
    let o = Command::new("bash")
        .arg(slurm.join("ablation.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("PHOTONAV", EXE)
        .output()
        .unwrap();
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no manifest line 3")
    );

    let e = ok(&photonav(&["ablate", "collect", s(&out)]));
    assert!(
        e.contains("4 finished runs aggregated (0 unfinished)"),
        "{e}"
    );
    let e = ok(&photonav(&emit));
    assert!(e.contains("every run is finished"), "{e}");
    assert_eq!(read(&slurm.join("manifest.txt")), "");
}

#[test]
fn bad_grids_and_folders_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("abl");
    for (text, needles) in [
        (
            TINY.replace("actor_h2 = 16", "actor_h3 = 16"),
            vec!["grid.toml", "`h16-T1`", "actor_h3"],
        ),
        (
            TINY.replace("snn_steps = 2", "snn_steps = 0"),
            vec!["grid.toml", "`h8-T2`", "snn_steps", "at least 1"],
        ),
        (
            TINY.replace("snn_steps = 2", "snn_steps = -2"),
            vec!["`h8-T2`", "key `snn_steps`"],
        ),
        (
            TINY.replace("threads = 1", "threads = 1\nbogus = 3"),
            vec!["[overrides]", "bogus"],
        ),
        (
            TINY.replace("seeds = [0, 1]", "seeds = [0, 1]\nsettings = 2"),
            vec!["unknown key `settings`"],
        ),
        ("seeds = [0]\n".to_string(), vec!["grid.toml", "empty grid"]),
        (
            TINY.replace("seeds = [0, 1]", "seeds = []"),
            vec!["seeds", "non-empty"],
        ),
        (
            TINY.replace("scenarios/empty.toml", "scenarios/none.toml"),
            vec!["`h16-T1`", "scenarios/none.toml", "not found"],
        ),
    ] {
        let g = write_grid(dir.path(), &text);
        let e = fails(&photonav(&["ablate", "--grid", s(&g), "--out", s(&out)]));
        for n in needles {
            assert!(e.contains(n), "{text}\n→ {e}");
        }
    }
    let e = fails(&photonav(&[
        "ablate",
        "--grid",
        s(&dir.path().join("missing.toml")),
        "--out",
        s(&out),
    ]));
    assert!(e.contains("missing.toml"), "{e}");
    let e = fails(&photonav(&["ablate", "collect", s(dir.path())]));
    assert!(
        e.contains("not an ablation folder") && e.contains("plan.json"),
        "{e}"
    );
    let g = write_grid(dir.path(), TINY);
    let e = fails(&photonav(&[
        "ablate",
        "--grid",
        s(&g),
        "--out",
        s(&out),
        "--jobs",
        "0",
    ]));
    assert!(e.contains("--jobs"), "{e}");
    let e = fails(&photonav(&["ablate", "--grid", s(&g)]));
    assert!(e.contains("usage"), "{e}");
}

/// Issue 17, finding 1: stopping `ablate` stops and waits for its `train` children (before,
/// they ran on as orphans and a rerun wrote beside them).
#[test]
fn a_stopped_ablate_stops_its_children() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(
        dir.path(),
        &TINY
            .replace("total_steps = 300", "total_steps = 10000000")
            .replace("seeds = [0, 1]", "seeds = [0]"),
    );
    let out = dir.path().join("grid");
    let child = Command::new(EXE)
        .args([
            "ablate",
            "--grid",
            s(&grid),
            "--out",
            s(&out),
            "--jobs",
            "2",
            "--quiet",
        ])
        .current_dir(ROOT)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Both runs have saved an epoch: their trains are running.
    let t0 = std::time::Instant::now();
    let started = |r: &str| out.join(r).join("metrics.csv").exists();
    while !(started("h16-T1/seed-0") && started("h8-T2/seed-0")) {
        assert!(t0.elapsed().as_secs() < 120, "runs did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pids: Vec<String> = ["h16-T1/seed-0", "h8-T2/seed-0"]
        .iter()
        .map(|r| read(&out.join(r).join("lock")).trim().to_string())
        .collect();
    assert!(
        Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("stopped with 2 runs unfinished"), "{e}");
    // Both trains have exited (no process with their pid), each after a clean save.
    for (r, pid) in ["h16-T1/seed-0", "h8-T2/seed-0"].iter().zip(&pids) {
        assert!(
            !Path::new(&format!("/proc/{pid}")).exists(),
            "{r}: train {pid} still runs"
        );
        assert!(
            read(&out.join(r).join("summary.json")).contains("\"interrupted\": true"),
            "{r}"
        );
        assert_eq!(read(&out.join(r).join("lock")), "", "{r}: released cleanly");
    }
}
