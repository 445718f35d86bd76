//! Shared by the Zenoh tests: a router on a free loopback port, a log that tests can read,
//! the bundled model and scenarios.
#![allow(dead_code)] // each test file uses a different part

use ros::link::{Connection, Log};
use ros::router::Router;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled Actor.
pub fn model() -> snn::SpikingActor {
    snn::SpikingActor::load(&root().join("models/spiking-td3-default.safetensors"))
        .expect("bundled model loads")
}

/// A scenario of the repository.
pub fn scenario(name: &str) -> navsim::Scenario {
    navsim::Scenario::from_file(root().join("scenarios").join(name)).expect("scenario loads")
}

/// A router on an ephemeral loopback port, and the connection to it.
pub fn router() -> (Router, Connection) {
    // Ask the OS for a free port, then hand it to Zenoh (a tiny race, fine on a test box).
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free loopback port")
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let r = Router::start(&ep).expect("router starts");
    (
        r,
        Connection {
            router: ep,
            domain: 0,
        },
    )
}

/// A log that keeps its lines (and echoes them to stderr for `--nocapture`).
#[derive(Clone, Default)]
pub struct Logbook(Arc<Mutex<Vec<String>>>);

impl Logbook {
    pub fn log(&self) -> Log {
        let lines = self.0.clone();
        Arc::new(move |l: &str| {
            eprintln!("{l}");
            lines.lock().unwrap().push(l.to_string());
        })
    }

    pub fn lines(&self) -> Vec<String> {
        self.0.lock().unwrap().clone()
    }

    /// Whether some line contains every one of `parts`.
    pub fn has(&self, parts: &[&str]) -> bool {
        self.lines()
            .iter()
            .any(|l| parts.iter().all(|p| l.contains(p)))
    }
}

/// Polls `f` every 10 ms until it holds or `timeout` passes.
pub fn wait_until(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    f()
}
