//! What the nodes share: the Zenoh session to the router, the log, ROS time stamps, and
//! subscriptions that hand over raw CDR so the node itself decodes (and reports) bad input.

use hiroz::Builder;
use hiroz::context::{ZContext, ZContextBuilder};
use hiroz::msg::{ZDeserializer, ZMessage};
use hiroz::node::ZNode;
use hiroz::pubsub::ZSub;
use hiroz::qos::QosProfile;
use hiroz::ros_msg::WithTypeInfo;
use hiroz_msgs::builtin_interfaces::Time;
use std::sync::Arc;
use std::sync::mpsc::Sender;
use std::time::Instant;
use thiserror::Error;

/// The default router endpoint, as `rmw_zenohd` listens.
pub const DEFAULT_ROUTER: &str = "tcp/127.0.0.1:7447";

/// A node or router could not start, or a publish failed.
#[derive(Debug, Error)]
pub enum RosError {
    /// Zenoh or hiroz refused (the message says why).
    #[error("{what}: {message}")]
    Zenoh {
        /// What was being done.
        what: String,
        /// The error from below.
        message: String,
    },
    /// A setting is out of its allowed range.
    #[error("{0}")]
    Setting(String),
}

impl RosError {
    /// Wraps a Zenoh/hiroz error with what was being done.
    pub fn zenoh(what: impl Into<String>, e: impl std::fmt::Display) -> Self {
        RosError::Zenoh {
            what: what.into(),
            message: e.to_string(),
        }
    }
}

/// Where a node connects: the router endpoint and the ROS domain id.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// Zenoh endpoint of the router, e.g. `tcp/127.0.0.1:7447`.
    pub router: String,
    /// ROS domain id (`ROS_DOMAIN_ID`), the first part of every key expression.
    pub domain: usize,
}

impl Default for Connection {
    fn default() -> Self {
        Connection {
            router: DEFAULT_ROUTER.into(),
            domain: 0,
        }
    }
}

/// Opens a hiroz context (a Zenoh peer session in rmw_zenoh's configuration: multicast
/// scouting off, connected to the router) and one node in it.
pub fn open_node(conn: &Connection, name: &str) -> Result<(ZContext, ZNode), RosError> {
    let ctx = ZContextBuilder::default()
        .with_domain_id(conn.domain)
        .with_router_endpoint(conn.router.clone())
        .map_err(|e| RosError::zenoh(format!("router endpoint {:?}", conn.router), e))?
        .build()
        .map_err(|e| RosError::zenoh(format!("connecting to the router at {}", conn.router), e))?;
    let node = ctx
        .create_node(name)
        .build()
        .map_err(|e| RosError::zenoh(format!("creating node {name}"), e))?;
    Ok((ctx, node))
}

/// Where log lines go (stderr in the binary, a buffer in tests).
pub type Log = Arc<dyn Fn(&str) + Send + Sync>;

/// A log that prints to stderr.
pub fn stderr_log() -> Log {
    Arc::new(|line: &str| eprintln!("{line}"))
}

/// A ROS time stamp for `secs` seconds.
pub fn ros_time(secs: f64) -> Time {
    let secs = secs.max(0.0);
    let whole = secs.floor();
    Time {
        sec: whole.min(f64::from(i32::MAX)) as i32,
        nanosec: (((secs - whole) * 1e9) as u32).min(999_999_999),
    }
}

/// Seconds since the Unix epoch (for stamps of nodes that run on the wall clock).
pub fn wall_secs() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Deserialises nothing: hands the CDR bytes over as they came.
pub struct RawCdr;

impl ZDeserializer for RawCdr {
    type Input<'a> = &'a [u8];
    type Output = Vec<u8>;
    type Error = std::convert::Infallible;
    fn deserialize(input: &[u8]) -> Result<Vec<u8>, Self::Error> {
        Ok(input.to_vec())
    }
}

/// A message as it arrived: which input (`tag`), its bytes, when.
pub struct Arrival<K> {
    /// Which subscription.
    pub tag: K,
    /// The CDR payload, undecoded.
    pub bytes: Vec<u8>,
    /// When it arrived.
    pub at: Instant,
}

/// Subscribes to `topic` with `T`'s type name and hash (so the key expression and the
/// liveliness token are rmw_zenoh's), sending each payload undecoded to `tx`.
pub fn subscribe_raw<T, K>(
    node: &ZNode,
    topic: &str,
    qos: QosProfile,
    tag: K,
    tx: Sender<Arrival<K>>,
) -> Result<ZSub<T, (), RawCdr>, RosError>
where
    T: ZMessage + WithTypeInfo + Send + Sync + 'static,
    K: Copy + Send + Sync + 'static,
{
    let tx = std::sync::Mutex::new(tx);
    node.create_sub::<T>(topic)
        .with_qos(qos)
        .with_serdes::<RawCdr>()
        .build_with_callback(move |bytes: Vec<u8>| {
            let at = Instant::now();
            if let Ok(tx) = tx.lock() {
                // A closed channel means the node is shutting down: nothing to do.
                let _ = tx.send(Arrival { tag, bytes, at });
            }
        })
        .map_err(|e| RosError::zenoh(format!("subscribing to {topic}"), e))
}

/// Decodes CDR bytes as `T`, with the reason on failure. A panic inside the decoder (it
/// should have none) is caught and reported like any other bad message.
pub fn decode<T>(bytes: &[u8]) -> Result<T, String>
where
    T: ZMessage,
    T::Serdes: for<'a> ZDeserializer<Input<'a> = &'a [u8], Output = T>,
{
    match std::panic::catch_unwind(|| <T::Serdes as ZDeserializer>::deserialize(bytes)) {
        Ok(Ok(m)) => Ok(m),
        Ok(Err(e)) => Err(format!("malformed CDR ({} bytes): {e}", bytes.len())),
        Err(_) => Err(format!(
            "malformed CDR ({} bytes): decoder panicked",
            bytes.len()
        )),
    }
}

/// The transient-local QoS (a late subscriber still gets the last message), for goals and
/// static transforms.
pub fn latched() -> QosProfile {
    QosProfile {
        durability: hiroz::qos::QosDurability::TransientLocal,
        history: hiroz::qos::QosHistory::KeepLast(std::num::NonZeroUsize::MIN),
        ..QosProfile::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_split_seconds_and_nanoseconds() {
        let t = ros_time(12.25);
        assert_eq!((t.sec, t.nanosec), (12, 250_000_000));
        let t = ros_time(-1.0);
        assert_eq!((t.sec, t.nanosec), (0, 0));
    }
}
