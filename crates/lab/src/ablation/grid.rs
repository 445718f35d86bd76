//! Grid files of `photonav ablate`: settings × seeds, expanded into resolved run configs.
//!
//! ```toml
//! base = "default.toml"      # relative to the grid file; omitted = TrainConfig defaults
//! seeds = [0, 1, 2]
//! [overrides]                # TrainConfig keys applied to every run
//! total_steps = 60000
//! [[setting]]
//! name = "128x128-T1"        # folder name: OUT/<name>/seed-<s>/
//! label = "128×128, T = 1"   # optional, for tables and figures
//! paper = { avg_reward = 58.22, avg_reward_std = 17.29, success_rate = 0.80, success_rate_std = 0.083 }
//! constrained = false        # any other key is a TrainConfig key
//! [[claim]]                  # optional: a statement the grid tests (see `claims`)
//! text = "128×128 is the best hidden size"
//! best = "128x128-T1"
//! over = ["100x100-T1"]
//! ```
//! Precedence: base < `[overrides]` < the setting's keys < the seed from `seeds`.

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use td3::TrainConfig;

/// Keys of a `[[setting]]` that are not TrainConfig keys.
const SETTING_KEYS: [&str; 3] = ["name", "label", "paper"];
/// Top-level keys of a grid file.
const TOP_KEYS: [&str; 5] = ["base", "seeds", "overrides", "setting", "claim"];

/// The paper's reported numbers for a setting (its Table 2; success as a fraction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paper {
    /// Mean average reward over the last 20% of epochs.
    pub avg_reward: f64,
    /// Its std.
    pub avg_reward_std: f64,
    /// Mean success rate (fraction) over the last 20% of epochs.
    pub success_rate: f64,
    /// Its std (fraction).
    pub success_rate_std: f64,
}

/// One `[[setting]]`: a name and the config it resolves to (before the seed).
#[derive(Clone, Debug)]
pub struct Setting {
    /// Folder name.
    pub name: String,
    /// Human-readable label (the name when not given).
    pub label: String,
    /// The setting's own TrainConfig keys as `key = value` (what it changes).
    pub changes: Vec<String>,
    /// The paper's numbers, when the grid gives them.
    pub paper: Option<Paper>,
    /// Resolved config (base, overrides, setting keys; seed not yet set).
    pub config: TrainConfig,
}

/// A parsed and validated grid file.
#[derive(Clone, Debug)]
pub struct Grid {
    /// The grid file.
    pub path: PathBuf,
    /// Seeds every setting runs with.
    pub seeds: Vec<u64>,
    /// Settings in file order.
    pub settings: Vec<Setting>,
    /// The paper's statements the grid tests, in file order.
    pub claims: Vec<super::claims::Claim>,
}

/// One run of the grid: a setting at a seed, in `OUT/<setting>/seed-<seed>/`.
#[derive(Clone, Debug)]
pub struct Run {
    /// Setting name.
    pub setting: String,
    /// Seed.
    pub seed: u64,
    /// Run folder.
    pub dir: PathBuf,
    /// Fully resolved config (what goes into `dir/config.toml`).
    pub config: TrainConfig,
}

/// The folder of a run relative to the ablation folder.
pub fn run_rel_dir(setting: &str, seed: u64) -> PathBuf {
    Path::new(setting).join(format!("seed-{seed}"))
}

/// Reads and validates a grid file, including that every setting's scenario exists
/// (relative to the working directory, as `photonav train` opens it).
pub fn load(path: &Path) -> Result<Grid> {
    let text = limits::read_to_string(path)
        .with_context(|| format!("cannot read grid file {}", path.display()))?;
    let grid = parse(&text, path)?;
    for s in &grid.settings {
        if !Path::new(&s.config.scenario).is_file() {
            bail!(
                "grid {}: setting `{}`: scenario `{}` not found (scenario paths are relative \
                 to the working directory)",
                path.display(),
                s.name,
                s.config.scenario
            );
        }
    }
    Ok(grid)
}

/// Parses and validates grid text; `path` names the file in errors and anchors `base`.
pub fn parse(text: &str, path: &Path) -> Result<Grid> {
    let file = path.display();
    let doc: toml::Table = toml::from_str(text).map_err(|e| anyhow!("grid {file}: {e}"))?;
    if let Some(k) = doc.keys().find(|k| !TOP_KEYS.contains(&k.as_str())) {
        bail!(
            "grid {file}: unknown key `{k}` (allowed: base, seeds, [overrides], [[setting]], \
             [[claim]])"
        );
    }

    let base_cfg = match doc.get("base") {
        None => TrainConfig::default(),
        Some(toml::Value::String(b)) => {
            let base = path.parent().unwrap_or(Path::new("")).join(b);
            let text = limits::read_to_string(&base)
                .with_context(|| format!("grid {file}: `base`: cannot read {}", base.display()))?;
            TrainConfig::from_toml_str(&text)
                .map_err(|e| anyhow!("grid {file}: base {}: {e}", base.display()))?
        }
        Some(v) => bail!("grid {file}: `base` = {v}: must be a file name (string)"),
    };

    let seeds = parse_seeds(doc.get("seeds")).map_err(|e| anyhow!("grid {file}: {e}"))?;

    // Start from the base's full table so that merging is a plain key overwrite.
    let mut common: toml::Table = toml::from_str(&base_cfg.to_toml_string())
        .map_err(|e| anyhow!("internal: config does not round-trip: {e}"))?;
    match doc.get("overrides") {
        None => {}
        Some(toml::Value::Table(t)) => {
            merge_checked(&mut common, t).map_err(|e| anyhow!("grid {file}: [overrides]: {e}"))?;
            resolve(&common).map_err(|e| anyhow!("grid {file}: [overrides]: {e}"))?;
        }
        Some(v) => bail!("grid {file}: `overrides` = {v}: must be a table ([overrides])"),
    }

    let list = match doc.get("setting") {
        Some(toml::Value::Array(a)) if !a.is_empty() => a,
        Some(toml::Value::Array(_)) | None => bail!(
            "grid {file}: empty grid: add at least one [[setting]] with a `name` and the \
             TrainConfig keys it changes"
        ),
        Some(v) => bail!("grid {file}: `setting` = {v}: must be a list of [[setting]] tables"),
    };
    let mut settings: Vec<Setting> = Vec::new();
    for (i, item) in list.iter().enumerate() {
        let toml::Value::Table(t) = item else {
            bail!(
                "grid {file}: setting #{}: must be a table ([[setting]])",
                i + 1
            );
        };
        let s = parse_setting(t, &common)
            .map_err(|e| anyhow!("grid {file}: setting #{} {e}", i + 1))?;
        if settings.iter().any(|o| o.name == s.name) {
            bail!(
                "grid {file}: setting #{} (`{}`): the name is used twice (names are folders)",
                i + 1,
                s.name
            );
        }
        settings.push(s);
    }
    let claims =
        parse_claims(doc.get("claim"), &settings).map_err(|e| anyhow!("grid {file}: {e}"))?;
    Ok(Grid {
        path: path.to_path_buf(),
        seeds,
        settings,
        claims,
    })
}

fn parse_claims(
    v: Option<&toml::Value>,
    settings: &[Setting],
) -> Result<Vec<super::claims::Claim>> {
    let Some(v) = v else {
        return Ok(Vec::new());
    };
    let claims: Vec<super::claims::Claim> = v
        .clone()
        .try_into()
        .map_err(|e| anyhow!("[[claim]]: {e} (keys: text, best + over, or same + margin)"))?;
    let names: Vec<&str> = settings.iter().map(|s| s.name.as_str()).collect();
    for c in &claims {
        c.validate(&names)?;
    }
    Ok(claims)
}

fn parse_seeds(v: Option<&toml::Value>) -> Result<Vec<u64>> {
    const HINT: &str =
        "`seeds` must be a non-empty list of distinct integers ≥ 0, e.g. seeds = [0, 1, 2]";
    let Some(toml::Value::Array(a)) = v else {
        bail!("{HINT}");
    };
    let mut seeds = Vec::new();
    for x in a {
        match x {
            toml::Value::Integer(i) if *i >= 0 && !seeds.contains(&(*i as u64)) => {
                seeds.push(*i as u64)
            }
            other => bail!("seed {other}: {HINT}"),
        }
    }
    if seeds.is_empty() {
        bail!("{HINT}");
    }
    Ok(seeds)
}

fn parse_setting(t: &toml::Table, common: &toml::Table) -> Result<Setting> {
    let name = match t.get("name") {
        Some(toml::Value::String(n)) if valid_name(n) => n.clone(),
        Some(v) => bail!(
            "`name` = {v}: must be a string of letters, digits, `.`, `_`, `-` (not starting \
             with `.`), e.g. \"128x128-T1\""
        ),
        None => bail!("has no `name` (a folder name such as \"128x128-T1\")"),
    };
    let ctx = |e: anyhow::Error| anyhow!("(`{name}`): {e}");
    let label = match t.get("label") {
        None => name.clone(),
        Some(toml::Value::String(l)) => l.clone(),
        Some(v) => return Err(ctx(anyhow!("`label` = {v}: must be a string"))),
    };
    let paper = match t.get("paper") {
        None => None,
        Some(v) => Some(v.clone().try_into::<Paper>().map_err(|e| {
            ctx(anyhow!(
                "`paper`: {e} (expected {{ avg_reward, avg_reward_std, success_rate, \
                 success_rate_std }}, success as a fraction)"
            ))
        })?),
    };
    let own: toml::Table = t
        .iter()
        .filter(|(k, _)| !SETTING_KEYS.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let mut merged = common.clone();
    merge_checked(&mut merged, &own).map_err(ctx)?;
    let config = resolve(&merged).map_err(ctx)?;
    Ok(Setting {
        changes: own.iter().map(|(k, v)| format!("{k} = {v}")).collect(),
        name,
        label,
        paper,
        config,
    })
}

fn valid_name(n: &str) -> bool {
    !n.is_empty()
        && !n.starts_with('.')
        && n.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
}

/// Overwrites `into` with `from`, checking each key on its own first so that an error
/// names the key (a whole-table error would not always).
fn merge_checked(into: &mut toml::Table, from: &toml::Table) -> Result<()> {
    for (k, v) in from {
        if k == "seed" {
            bail!("key `seed`: seeds come from the grid's `seeds` list, not from a setting");
        }
        let mut one = toml::Table::new();
        one.insert(k.clone(), v.clone());
        toml::Value::Table(one)
            .try_into::<TrainConfig>()
            .map_err(|e| anyhow!("key `{k}`: {e}"))?;
        into.insert(k.clone(), v.clone());
    }
    Ok(())
}

fn resolve(t: &toml::Table) -> Result<TrainConfig> {
    let cfg: TrainConfig = toml::Value::Table(t.clone())
        .try_into()
        .map_err(|e| anyhow!("{e}"))?;
    cfg.validate().map_err(|e| anyhow!("{e}"))?;
    Ok(cfg)
}

impl Grid {
    /// Every run, with folders under `out`: seed by seed, each seed's settings in file
    /// order, so that a grid stopped part-way has every setting at its first seeds.
    pub fn expand(&self, out: &Path) -> Vec<Run> {
        let mut runs = Vec::new();
        for &seed in &self.seeds {
            for s in &self.settings {
                let mut config = s.config.clone();
                config.seed = seed;
                runs.push(Run {
                    setting: s.name.clone(),
                    seed,
                    dir: out.join(run_rel_dir(&s.name, seed)),
                    config,
                });
            }
        }
        runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(text: &str) -> Result<Grid> {
        // Anchored in the real configs/ so that `base = "default.toml"` resolves.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/test-grid.toml");
        parse(text, Path::new(path))
    }

    #[test]
    fn expands_settings_times_seeds_with_precedence() {
        let g = grid(
            r#"
            base = "default.toml"
            seeds = [3, 1]
            [overrides]
            total_steps = 1000
            actor_h1 = 64
            [[setting]]
            name = "a"
            actor_h1 = 32
            [[setting]]
            name = "b"
            snn_steps = 4
            constrained = false
            paper = { avg_reward = 1.0, avg_reward_std = 2.0, success_rate = 0.5, success_rate_std = 0.1 }
            "#,
        )
        .unwrap();
        let runs = g.expand(Path::new("OUT"));
        let ids: Vec<_> = runs
            .iter()
            .map(|r| (r.dir.clone(), r.config.seed))
            .collect();
        assert_eq!(
            ids,
            [
                (PathBuf::from("OUT/a/seed-3"), 3),
                (PathBuf::from("OUT/b/seed-3"), 3),
                (PathBuf::from("OUT/a/seed-1"), 1),
                (PathBuf::from("OUT/b/seed-1"), 1)
            ]
        );
        // Setting beats overrides, overrides beat the base (default.toml: lr 1e-4).
        assert_eq!(runs[0].config.actor_h1, 32);
        assert_eq!(runs[1].config.actor_h1, 64);
        assert_eq!(
            (runs[1].config.snn_steps, runs[1].config.constrained),
            (4, false)
        );
        assert!(runs.iter().all(|r| r.config.total_steps == 1000));
        assert!(runs.iter().all(|r| r.config.actor_lr == 1e-4));
        assert_eq!(
            g.settings[1].changes,
            ["constrained = false", "snn_steps = 4"]
        );
        assert_eq!(g.settings[1].paper.as_ref().unwrap().success_rate, 0.5);
        assert!(g.settings[0].paper.is_none());
    }

    #[test]
    fn bad_grids_name_file_setting_and_key() {
        let head = "seeds = [0]\n";
        for (text, needles) in [
            (
                "seeds = [0]\n".to_string(),
                vec!["test-grid.toml", "empty grid"],
            ),
            (format!("{head}setting = []\n"), vec!["empty grid"]),
            (
                "[[setting]]\nname = \"a\"\n".into(),
                vec!["seeds", "non-empty"],
            ),
            (
                "seeds = []\n[[setting]]\nname = \"a\"\n".into(),
                vec!["seeds"],
            ),
            (
                "seeds = [0, 0]\n[[setting]]\nname = \"a\"\n".into(),
                vec!["distinct"],
            ),
            (
                "seeds = [-1]\n[[setting]]\nname = \"a\"\n".into(),
                vec!["≥ 0"],
            ),
            (
                format!("{head}sedes = 1\n"),
                vec!["unknown key `sedes`", "allowed"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\nactor_h3 = 1\n"),
                vec!["`a`", "actor_h3"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\nactor_h1 = 0\n"),
                vec!["`a`", "actor_h1", "at least 1"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\nactor_h1 = \"big\"\n"),
                vec!["`a`", "key `actor_h1`"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\nseed = 4\n"),
                vec!["`a`", "seed"],
            ),
            (
                format!("{head}[[setting]]\nactor_h1 = 8\n"),
                vec!["setting #1", "no `name`"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a/b\"\n"),
                vec!["`name`"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\n[[setting]]\nname = \"a\"\n"),
                vec!["setting #2", "twice"],
            ),
            (
                format!("{head}[overrides]\nbatch_sise = 3\n[[setting]]\nname = \"a\"\n"),
                vec!["[overrides]", "batch_sise"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\nsurrogate = \"relu\"\n"),
                vec!["`a`", "surrogate", "arctan"],
            ),
            (
                format!("{head}[[setting]]\nname = \"a\"\npaper = {{ avg_reward = 1.0 }}\n"),
                vec!["`a`", "paper"],
            ),
            (
                format!("base = \"nope.toml\"\n{head}[[setting]]\nname = \"a\"\n"),
                vec!["base", "nope.toml"],
            ),
            ("seeds = [0\n".into(), vec!["test-grid.toml"]),
        ] {
            let e = format!("{:#}", grid(&text).unwrap_err());
            for n in needles {
                assert!(e.contains(n), "{text:?}: {e:?} lacks {n:?}");
            }
        }
    }

    #[test]
    fn the_committed_grids_load_and_the_200k_grid_reuses_the_pilot() {
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs"));
        let grids = [
            "ablation-table2.toml",
            "ablation-lidar-clamp.toml",
            "ablation-pilot.toml",
            "table2-200k.toml",
            "table2-200k-clamp.toml",
            "history-200k.toml",
        ];
        let loaded: Vec<Grid> = grids
            .iter()
            .map(|g| {
                // `parse`, not `load`: scenario paths are relative to the repository root,
                // not to this test's working directory.
                let path = root.join(g);
                let text = std::fs::read_to_string(&path).unwrap();
                parse(&text, &path).unwrap_or_else(|e| panic!("{g}: {e}"))
            })
            .collect();
        let (pilot, full, clamp) = (&loaded[2], &loaded[3], &loaded[4]);
        assert_eq!(full.seeds, vec![0, 1, 2, 3, 4]);
        assert_eq!(full.settings.len(), 7);
        // Seed 0 of every setting is the pilot's run, key for key, so its folder can be
        // reused; the clamp grid differs from it in the LiDAR input alone.
        let seed0 = |g: &Grid| {
            g.expand(Path::new("/out"))
                .into_iter()
                .filter(|r| r.seed == 0)
        };
        for (a, b) in seed0(pilot).zip(seed0(full)) {
            assert_eq!(a.setting, b.setting);
            assert_eq!(
                a.config.to_toml_string(),
                b.config.to_toml_string(),
                "{}",
                a.setting
            );
        }
        for (a, b) in seed0(full).zip(seed0(clamp)) {
            assert_eq!(format!("{}-clamp", a.setting), b.setting);
            let mut unclamped = b.config.clone();
            unclamped.lidar_clip = a.config.lidar_clip;
            assert_eq!(
                a.config.to_toml_string(),
                unclamped.to_toml_string(),
                "{}",
                a.setting
            );
            assert_eq!((a.config.lidar_clip, b.config.lidar_clip), (0.0, 2.0));
        }
        // The history screen's default row is the clamp grid's constrained row, seed for
        // seed, so its runs count for both; its history row differs in that key alone.
        let history = loaded[5].expand(Path::new("/out"));
        let clamp_runs = clamp.expand(Path::new("/out"));
        for seed in 0..5 {
            let pick = |runs: &[Run], name: &str| {
                let r = runs.iter().find(|r| r.setting == name && r.seed == seed);
                r.unwrap().config.clone()
            };
            let default = pick(&history, "default-200k");
            let constrained = pick(&clamp_runs, "128x128-T1-constrained-clamp");
            assert_eq!(default.to_toml_string(), constrained.to_toml_string());
            let mut with_history = pick(&history, "history1-200k");
            assert_eq!(with_history.obs_history, 1);
            with_history.obs_history = 0;
            assert_eq!(with_history.to_toml_string(), default.to_toml_string());
        }
    }
}
