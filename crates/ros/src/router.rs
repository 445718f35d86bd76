//! `photonav ros router`: a Zenoh router inside the process, configured as rmw_zenoh's
//! `rmw_zenohd` (router mode, multicast scouting off, timestamping on for transient-local
//! topics), for users who do not run `rmw_zenohd` or `zenohd`.

use crate::link::RosError;
use zenoh::Wait;

/// A running router; dropping it closes the router.
pub struct Router {
    session: zenoh::Session,
    /// The endpoint it listens on.
    pub listen: String,
}

impl Router {
    /// Starts a router listening on `listen` (a Zenoh endpoint such as
    /// `tcp/127.0.0.1:7447`).
    pub fn start(listen: &str) -> Result<Router, RosError> {
        let config = hiroz::config::RouterConfigBuilder::new()
            .with_listen_endpoint(listen)
            .build_config()
            .map_err(|e| RosError::zenoh(format!("router config for {listen:?}"), e))?;
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| RosError::zenoh(format!("starting a router on {listen}"), e))?;
        Ok(Router {
            session,
            listen: listen.to_string(),
        })
    }

    /// The router's Zenoh id.
    pub fn zid(&self) -> String {
        self.session.zid().to_string()
    }
}
