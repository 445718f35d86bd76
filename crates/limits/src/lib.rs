//! The bounds on every size and duration photonav takes from a file or the command line.
//!
//! Every parser checks an untrusted count against one [`Limit`] of the table below before it
//! allocates or loops on it, and [`memory`] refuses an allocation the machine cannot hold, so a
//! 79 KB model file that claims `T = 1e9` is an error naming `T` and its limit instead of a
//! 512 GB allocation abort. Each limit can be raised for one process with an environment
//! variable (`PHOTONAV_MAX_RAYS=200000`), which the error message names; the defaults sit far
//! above every configuration the project uses.
//!
//! This crate is at the bottom of the workspace (it depends on nothing of photonav), so
//! `navsim`, `snn`, `td3`, `dfbsa`, `coinfer` and the binary share one table without an arrow
//! up the pipeline.
//!
//! ```
//! let t = limits::SNN_STEPS.check(4u64).unwrap();
//! assert_eq!(t, 4);
//! let e = limits::SNN_STEPS.check(1_000_000_000u64).unwrap_err().to_string();
//! assert!(e.contains("PHOTONAV_MAX_SNN_STEPS"), "{e}");
//! ```

use std::io::Read;
use std::path::Path;

/// A named upper bound on one kind of input value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    /// Environment variable suffix: the override is `PHOTONAV_MAX_<KEY>`.
    pub key: &'static str,
    /// What is counted, for messages (`"LiDAR rays"`).
    pub what: &'static str,
    /// The bound when no override is set.
    pub default: u64,
}

/// A value outside its limit, or an allocation the machine cannot hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// The value exceeds the limit.
    #[error("{value} {what} exceeds the limit of {max} (set PHOTONAV_MAX_{key}=N to raise it)")]
    TooLarge {
        /// What was counted.
        what: &'static str,
        /// The value found.
        value: String,
        /// The limit in force.
        max: u64,
        /// The limit's key.
        key: &'static str,
    },
    /// The override variable is not a whole number.
    #[error("PHOTONAV_MAX_{key}={value:?} is not a whole number")]
    BadOverride {
        /// The limit's key.
        key: &'static str,
        /// The variable's text.
        value: String,
    },
    /// The allocation would need more memory than allowed.
    #[error(
        "{what} needs {need} bytes of memory, more than the {max} allowed \
         (available memory, or PHOTONAV_MAX_MEMORY=BYTES)"
    )]
    Memory {
        /// What would be allocated.
        what: String,
        /// Bytes it needs (saturated at u128::MAX).
        need: u128,
        /// Bytes allowed.
        max: u64,
    },
}

// The table. Defaults are generous: two or more orders of magnitude above the project's own
// configurations, low enough that the work they allow fits in memory and in hours, not years.

/// LiDAR rays per scan (the project uses 180).
pub const RAYS: Limit = Limit::new("RAYS", "LiDAR rays", 100_000);
/// Spiking time steps T per control step (the project uses 1).
pub const SNN_STEPS: Limit = Limit::new("SNN_STEPS", "spiking time steps T", 10_000);
/// Earlier LiDAR scans stacked into an observation (the project uses 0 or 1).
pub const OBS_HISTORY: Limit = Limit::new("OBS_HISTORY", "earlier scans in an observation", 64);
/// Control periods between a command and its effect (`robot.action_delay`).
pub const ACTION_DELAY: Limit =
    Limit::new("ACTION_DELAY", "control periods of action delay", 1_000);
/// Width of one hidden layer, Actor or Critic (the project uses 128 and 800).
pub const HIDDEN: Limit = Limit::new("HIDDEN", "hidden-layer neurons", 65_536);
/// Transitions in the replay buffer (the project uses 1e6).
pub const BUFFER_SIZE: Limit = Limit::new("BUFFER_SIZE", "replay-buffer transitions", 100_000_000);
/// Episodes in one evaluation (the project uses 100).
pub const EPISODES: Limit = Limit::new("EPISODES", "episodes", 10_000_000);
/// Environment steps of one training run (the project uses 1.5e5).
pub const TOTAL_STEPS: Limit = Limit::new("TOTAL_STEPS", "environment steps", 10_000_000_000);
/// Steps of one episode before truncation (the project uses 500).
pub const EPISODE_STEPS: Limit = Limit::new("EPISODE_STEPS", "steps per episode", 10_000_000);
/// Simulated laser time of one command, in picoseconds (the paper's windows are 5 ns).
pub const SIM_TIME_PS: Limit = Limit::new("SIM_TIME_PS", "ps of simulated laser time", 100_000_000);
/// Values (rows × channels) of one exported waveform file: 1e9 values is ≈ 2–10 GB of CSV.
pub const EXPORT_VALUES: Limit = Limit::new(
    "EXPORT_VALUES",
    "values (rows × channels) in one export file",
    1_000_000_000,
);
/// Points of one recorded simulation trace (each holds time and state, ≈ 48 bytes).
pub const TRACE_POINTS: Limit = Limit::new(
    "TRACE_POINTS",
    "points of a recorded laser trace",
    100_000_000,
);
/// Pixels of one occupancy-map image, checked before it is decoded.
pub const MAP_PIXELS: Limit = Limit::new("MAP_PIXELS", "map pixels", 400_000_000);
/// Bytes of one input file (scenario, map, config, model, trace, action or observation file).
pub const FILE_BYTES: Limit = Limit::new("FILE_BYTES", "bytes of input file", 1 << 30);
/// Rows of one input table (observations, actions, trace samples).
pub const ROWS: Limit = Limit::new("ROWS", "rows", 100_000_000);

impl Limit {
    /// A limit named `key` (the override is `PHOTONAV_MAX_<key>`).
    pub const fn new(key: &'static str, what: &'static str, default: u64) -> Self {
        Limit { key, what, default }
    }

    /// The limit in force: the override variable if set, else the default.
    pub fn max(&self) -> Result<u64, LimitError> {
        match std::env::var(format!("PHOTONAV_MAX_{}", self.key)) {
            Err(_) => Ok(self.default),
            Ok(text) => parse_count(&text).ok_or(LimitError::BadOverride {
                key: self.key,
                value: text,
            }),
        }
    }

    /// `value` if it is within the limit.
    pub fn check<T: Copy + Into<u128> + ToString>(&self, value: T) -> Result<T, LimitError> {
        let max = self.max()?;
        if value.into() <= u128::from(max) {
            Ok(value)
        } else {
            Err(self.too_large(value.to_string(), max))
        }
    }

    /// `value` if it is within the limit (a measured quantity, e.g. picoseconds); NaN fails.
    pub fn check_f64(&self, value: f64) -> Result<f64, LimitError> {
        let max = self.max()?;
        if value <= max as f64 {
            Ok(value)
        } else {
            Err(self.too_large(value.to_string(), max))
        }
    }

    fn too_large(&self, value: String, max: u64) -> LimitError {
        LimitError::TooLarge {
            what: self.what,
            value,
            max,
            key: self.key,
        }
    }
}

/// A whole number as written in an override: `200000`, `2e5` or `1_000`.
fn parse_count(text: &str) -> Option<u64> {
    let t = text.trim().replace('_', "");
    t.parse::<u64>().ok().or_else(|| {
        let v: f64 = t.parse().ok()?;
        (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= u64::MAX as f64).then_some(v as u64)
    })
}

/// Bytes a process may allocate for one buffer: `PHOTONAV_MAX_MEMORY` if set, else the
/// available memory the kernel reports (`MemAvailable`), else 8 GiB.
pub fn memory_budget() -> Result<u64, LimitError> {
    if let Ok(text) = std::env::var("PHOTONAV_MAX_MEMORY") {
        return parse_count(&text).ok_or(LimitError::BadOverride {
            key: "MEMORY",
            value: text,
        });
    }
    Ok(available_memory().unwrap_or(8 << 30))
}

fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Checks, before allocating, that `count` elements of `elem_bytes` each fit the memory
/// budget; `what` names the buffer in the message. Overflowing products fail too.
pub fn memory(what: &str, count: u128, elem_bytes: u128) -> Result<(), LimitError> {
    let need = count.saturating_mul(elem_bytes);
    let max = memory_budget()?;
    if need <= u128::from(max) {
        Ok(())
    } else {
        Err(LimitError::Memory {
            what: what.to_string(),
            need,
            max,
        })
    }
}

/// An error of a bounded read: the file could not be read, or it is over [`FILE_BYTES`].
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The operating system refused.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The file is larger than the limit.
    #[error(transparent)]
    Limit(#[from] LimitError),
}

impl From<ReadError> for std::io::Error {
    fn from(e: ReadError) -> Self {
        match e {
            ReadError::Io(e) => e,
            ReadError::Limit(l) => std::io::Error::new(std::io::ErrorKind::FileTooLarge, l),
        }
    }
}

/// Reads a whole file, stopping at [`FILE_BYTES`] + 1 bytes: a device that never ends
/// (`/dev/zero`) or a huge file is an error, never a hang or an abort.
pub fn read_file(path: &Path) -> Result<Vec<u8>, ReadError> {
    let max = FILE_BYTES.max()?;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(max.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(FILE_BYTES.too_large(format!("more than {max}"), max).into());
    }
    Ok(bytes)
}

/// [`read_file`] as UTF-8 text.
pub fn read_to_string(path: &Path) -> Result<String, ReadError> {
    String::from_utf8(read_file(path)?).map_err(|e| {
        ReadError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            e.utf8_error(),
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_passes_values_up_to_the_limit_and_names_it_above() {
        let l = Limit::new("TEST_A", "widgets", 10);
        assert_eq!(l.check(10u64), Ok(10));
        let e = l.check(11u64).unwrap_err().to_string();
        assert_eq!(
            e,
            "11 widgets exceeds the limit of 10 (set PHOTONAV_MAX_TEST_A=N to raise it)"
        );
        assert!(l.check_f64(f64::NAN).is_err());
        assert!(l.check_f64(1e308).is_err());
        assert_eq!(l.check_f64(9.5), Ok(9.5));
    }

    #[test]
    fn overrides_raise_the_limit_and_bad_overrides_are_errors() {
        // Keys unique to this test: the environment is shared by the test threads.
        let l = Limit::new("TEST_B", "widgets", 10);
        unsafe { std::env::set_var("PHOTONAV_MAX_TEST_B", "2e3") };
        assert_eq!(l.check(2000u64), Ok(2000));
        assert!(l.check(2001u64).is_err());
        unsafe { std::env::set_var("PHOTONAV_MAX_TEST_B", "lots") };
        let e = l.check(1u64).unwrap_err().to_string();
        assert!(e.contains("PHOTONAV_MAX_TEST_B=\"lots\""), "{e}");
        unsafe { std::env::remove_var("PHOTONAV_MAX_TEST_B") };
    }

    #[test]
    fn memory_refuses_products_that_overflow_or_exceed_the_budget() {
        assert!(memory("small", 1024, 4).is_ok());
        let e = memory("T × h1 buffer", u128::from(u64::MAX), u128::from(u64::MAX)).unwrap_err();
        assert!(e.to_string().contains("T × h1 buffer"), "{e}");
        assert!(memory("half an exabyte", 1 << 59, 1).is_err());
    }

    #[test]
    fn bounded_reads_stop_at_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_to_string(&p).unwrap(), "hello");
        // /dev/zero never ends; the read stops one byte past the limit.
        if Path::new("/dev/zero").exists() {
            unsafe { std::env::set_var("PHOTONAV_MAX_FILE_BYTES", "4096") };
            let e = read_file(Path::new("/dev/zero")).unwrap_err().to_string();
            unsafe { std::env::remove_var("PHOTONAV_MAX_FILE_BYTES") };
            assert!(e.contains("PHOTONAV_MAX_FILE_BYTES"), "{e}");
        }
    }
}
