//! The robot abstraction collection needs.

/// A robot's reported state: `[p_north, p_east, v_north, v_east]` (NED, metres, m/s).
pub type LinkState = [f64; 4];

/// A robot as collection sees it: read its state, send it a velocity, let time pass.
pub trait CollectLink {
    /// A short name recorded in the dataset's session line (`sim`, `bridge:robomaster_1`).
    fn source(&self) -> String;
    /// The robot's description for the dataset (its config, namespace, ...).
    fn describe(&self) -> serde_json::Value;
    /// The latest reported state.
    fn state(&mut self) -> anyhow::Result<LinkState>;
    /// Command a velocity `[v_north, v_east]`; returns the velocity really sent (a link may
    /// clamp it or refuse it, e.g. a safety stop gives zero).
    fn send(&mut self, v: [f64; 2]) -> anyhow::Result<[f64; 2]>;
    /// Let `seconds` pass (simulated time for a model, a sleep for a real robot).
    fn wait(&mut self, seconds: f64) -> anyhow::Result<()>;
    /// Stop the robot (zero velocity); called at the end and on error.
    fn stop(&mut self) -> anyhow::Result<()>;
}
