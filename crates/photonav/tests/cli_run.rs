//! `photonav run` and `photonav report` as a newcomer runs them.

mod common;

use common::photonav;
use std::path::Path;

#[test]
fn run_writes_everything_it_promises() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a run with spaces");
    let o = photonav(&["run", "--episodes", "3", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("| navigation success (arena) |"),
        "{stdout}"
    );
    // The run's array is noiseless: its error is labelled a consistency check and the
    // paper's lab measurement is not set beside it.
    for task in ["Task 1", "Task 2"] {
        let row = stdout
            .lines()
            .find(|l| l.starts_with(&format!("| co-inference error, {task}")))
            .unwrap_or_else(|| panic!("no {task} row in {stdout}"));
        assert!(row.contains("noiseless array (consistency check)"), "{row}");
        assert!(row.ends_with("| — |"), "{row}");
    }
    for f in [
        "report.md",
        "report.html",
        "summary.json",
        "trajectories.png",
        "trajectories.svg",
        "trajectories-dynamic.png",
        "training-curves.png",
        "laser/fig2e_threshold.png",
        "laser/frequency_vs_bias.svg",
        "coinfer-task1/coinfer.json",
        "coinfer-task2/discrepancy_map.png",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["arena"]["episodes"], 3);
    // The bundled Actor's layer 2 has 256 neurons, one laser each.
    for t in ["task1", "task2"] {
        let c = &s["coinfer"][t];
        assert_eq!(c["channels"], 256);
        let (m, n) = (
            c["mismatches"].as_f64().unwrap(),
            c["samples"].as_f64().unwrap(),
        );
        assert!((c["error_rate"].as_f64().unwrap() - m / (256.0 * n)).abs() < 1e-12);
    }
    // Energy of 256 lasers at the paper's operating point: 32.0731 mW × 256 = 8.2107 W,
    // × 191.2046 ps = 1.56993 nJ (the paper's 128 lasers: 0.785 nJ).
    assert_eq!(s["energy"]["lasers"], 256);
    let nj = s["energy"]["energy_nj_per_inference"].as_f64().unwrap();
    assert!((nj - 1.56993).abs() < 1e-4, "{nj}");
    assert!(
        stdout
            .contains("| energy per inference (nJ; 256 lasers, the paper's 128) | 1.570 | 0.78 |"),
        "{stdout}"
    );
    // The markdown links figures relatively; the HTML inlines them.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("](trajectories.png)") && !md.contains("](/"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.matches("<svg").count() >= 6 && !html.contains("src=\"") && !html.contains(".png\"")
    );

    // `report` regenerates the same files from the folder.
    std::fs::remove_file(out.join("report.html")).unwrap();
    let o = photonav(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("report.html").exists());
}

#[test]
fn report_on_broken_training_folders_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path();
    // Missing metrics and nothing else: a clear "nothing to report".
    let o = photonav(&["report", run.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to report"));
    // Corrupt metrics.csv: names the file, line and column.
    let m = run.join("metrics.csv");
    std::fs::write(
        &m,
        "epoch,env_steps,avg_reward,success_rate\n1,5000,-3.5,0.1\n2,10000,oops,0.2\n",
    )
    .unwrap();
    let o = photonav(&["report", run.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("metrics.csv")
            && e.contains("line 3")
            && e.contains("avg_reward")
            && !e.contains("panicked"),
        "{e}"
    );
    std::fs::write(&m, "").unwrap();
    let e =
        String::from_utf8_lossy(&photonav(&["report", run.to_str().unwrap()]).stderr).to_string();
    assert!(e.contains("empty file"), "{e}");
    std::fs::write(&m, "epoch,env_steps\n1,5\n").unwrap();
    let e =
        String::from_utf8_lossy(&photonav(&["report", run.to_str().unwrap()]).stderr).to_string();
    assert!(e.contains("missing column"), "{e}");
    assert!(!Path::new(&run.join("report.md")).exists());
}
