//! The bridge's TOML configuration (`murmur-bridge run --config FILE`). Every section has a
//! default, so an empty file (or none) is a working local setup: listen on
//! tcp/127.0.0.1:7447, multicast scouting off, bridge every `/robomaster_<i>` on DDS domain 0.

use std::{collections::BTreeMap, path::PathBuf, time::Duration};

use murmur_robot_model::Arena;
use serde::{Deserialize, Serialize};

use crate::core::{ControlMode, GateConfig, Limits};
use crate::names::{NameError, RobotFilter, RobotId};

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read bridge config {path}: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    /// The TOML does not match the schema (unknown key, wrong type...).
    #[error("bridge config {path} is invalid: {source}")]
    Parse { path: PathBuf, source: Box<toml::de::Error> },
    /// A value is out of range.
    #[error("bridge config: `{key}` {why}")]
    Invalid { key: String, why: String },
    /// A robot name or the namespace pattern is wrong.
    #[error("bridge config: {0}")]
    Name(#[from] NameError),
    /// The site file `limits.site` names cannot be read, or disagrees with the config.
    #[error("bridge config: `limits.site` {path}: {why}")]
    Site { path: PathBuf, why: String },
}

/// What the bridge reads of a site file (`configs/site.toml`): its arena. The places are the
/// console's to read and check.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SiteArena {
    arena: Arena,
    /// Read only so that the file's schema is checked.
    #[serde(default, rename = "places")]
    _places: Vec<toml::Table>,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct BridgeConfig {
    /// The ROS 2 (DDS) side.
    pub ros: RosConfig,
    /// The Zenoh side.
    pub zenoh: ZenohConfig,
    /// Commands, deadman and republishing.
    pub command: CommandConfig,
    /// Speed limits and geofence.
    pub limits: LimitsConfig,
    /// Status output.
    pub status: StatusConfig,
}

/// `[ros]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RosConfig {
    /// DDS domain id (ROS_DOMAIN_ID).
    pub domain_id: u16,
    /// ROS 2 distribution of the robots; must be the one this build was compiled for.
    pub distro: String,
    /// Regular expression a namespace must match to be bridged (anchored).
    pub namespace_pattern: String,
    /// Discover robots from the ROS graph (topics `/<ns>/current_state`).
    pub discover: bool,
    /// Robots bridged from the start, discovered or not.
    pub robots: Vec<String>,
    /// If not empty, only these robots are bridged (discovered, listed or commanded).
    pub allow: Vec<String>,
    /// History depth of the bridge's current_state readers. Depth is local to the reader and
    /// does not affect matching with Freyja's depth-1 writer; more than 1 absorbs bursts.
    pub state_depth: usize,
    /// Seconds between graph discovery scans.
    pub discovery_interval: f64,
}

impl Default for RosConfig {
    fn default() -> Self {
        Self {
            domain_id: 0,
            distro: "humble".into(),
            namespace_pattern: r"robomaster_\d+".into(),
            discover: true,
            robots: Vec::new(),
            allow: Vec::new(),
            state_depth: 8,
            discovery_interval: 0.5,
        }
    }
}

/// Zenoh session mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    /// Peer (default): others connect to us, or we connect to them.
    #[default]
    Peer,
    /// Client of a router (zenohd).
    Client,
}

/// `[zenoh]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZenohConfig {
    /// A zenoh JSON5 config file (TLS, access control, ...). Its values are the base; `mode`,
    /// `listen`, `connect` and `multicast_scouting` below are applied on top.
    pub config_file: Option<PathBuf>,
    /// Session mode; unset = the config file's, else `peer`.
    pub mode: Option<ZenohMode>,
    /// Endpoints to listen on; unset = the config file's, else `["tcp/127.0.0.1:7447"]`.
    pub listen: Option<Vec<String>>,
    /// Endpoints to connect to; unset = the config file's, else none.
    pub connect: Option<Vec<String>>,
    /// UDP multicast scouting (off: it would announce the bridge on every interface).
    pub multicast_scouting: bool,
    /// Liveliness key expression console sessions declare; a token that disappears is a lost
    /// link. Empty disables this check (the command deadman still applies).
    pub console_liveliness: String,
}

impl Default for ZenohConfig {
    fn default() -> Self {
        Self {
            config_file: None,
            mode: None,
            listen: None,
            connect: None,
            multicast_scouting: false,
            console_liveliness: crate::fleet::CONSOLE_LIVELINESS_KEYEXPR.into(),
        }
    }
}

/// `[command]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommandConfig {
    /// `vel-only` or `pos-vel` (Freyja's controller on the robots).
    pub mode: ControlMode,
    /// Republish rate of the current command, Hz.
    pub rate_hz: f64,
    /// Deadman: seconds without a new command before one zero reference.
    pub command_timeout: f64,
    /// Seconds without robot state before one zero reference.
    pub state_timeout: f64,
    /// Seconds to wait after the shutdown zeros before exiting (reliable delivery).
    pub shutdown_grace: f64,
    /// A new command is published at once at most this often per robot, Hz; faster ones only
    /// replace what the next republish sends (a flood reaches DDS at this rate).
    pub max_publish_hz: f64,
}

impl Default for CommandConfig {
    fn default() -> Self {
        Self {
            mode: ControlMode::VelOnly,
            rate_hz: 10.0,
            command_timeout: 1.5,
            state_timeout: 0.5,
            shutdown_grace: 0.3,
            max_publish_hz: 50.0,
        }
    }
}

/// `[limits]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsConfig {
    /// Speed limit for every robot, m/s.
    pub max_speed: f64,
    /// Per-robot speed limits, m/s, overriding `max_speed`.
    pub per_robot: BTreeMap<String, f64>,
    /// Arena side, metres (square, centred on the origin).
    pub arena_size: f64,
    /// A site file whose arena the geofence enforces (the one the console reads with
    /// `--site`), relative to this config's directory; then `arena_size` is the site's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub site: Option<PathBuf>,
    /// Robot body radius, metres.
    pub radius: f64,
    /// Geofence look-ahead, seconds.
    pub lookahead: f64,
}

impl Default for LimitsConfig {
    fn default() -> Self {
        Self {
            max_speed: 0.5,
            per_robot: BTreeMap::new(),
            arena_size: Arena::default().size,
            site: None,
            radius: 0.25,
            lookahead: 0.5,
        }
    }
}

/// `[status]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StatusConfig {
    /// Seconds between status lines on stderr (0 = off).
    pub interval: f64,
}

impl Default for StatusConfig {
    fn default() -> Self {
        Self { interval: 2.0 }
    }
}

/// `v` within `(0, max]`, or `[0, max]` when `zero` is allowed (off). The upper bounds keep
/// every duration representable (a `Duration` of 1e300 s panics) and name what a fleet can
/// use; the unit is in the message.
fn within(key: &str, v: f64, max: f64, unit: &str, zero: bool) -> Result<(), ConfigError> {
    let low_ok = if zero { v >= 0.0 } else { v > 0.0 };
    if v.is_finite() && low_ok && v <= max {
        return Ok(());
    }
    let range = if zero {
        format!("from 0 (off) to {max}")
    } else {
        format!("more than 0 and at most {max}")
    };
    Err(ConfigError::Invalid { key: key.into(), why: format!("= {v:?} must be {range} {unit}") })
}

/// [`within`] for a value that must be positive.
fn positive(key: &str, v: f64, max: f64, unit: &str) -> Result<(), ConfigError> {
    within(key, v, max, unit, false)
}

/// The arena side of the site file at `path`; `configured`: the config's own `arena_size`,
/// which must agree.
fn site_arena(path: &std::path::Path, configured: Option<f64>) -> Result<f64, ConfigError> {
    let bad = |why: String| ConfigError::Site { path: path.into(), why };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot be read ({e})")))?;
    let site: SiteArena =
        toml::from_str(&text).map_err(|e| bad(format!("is not a site file: {}", e.message())))?;
    match configured {
        Some(size) if (size - site.arena.size).abs() > 1e-9 => Err(bad(format!(
            "has a {} m arena, but `limits.arena_size` is {size} m: drop `arena_size`, the site's is used",
            site.arena.size
        ))),
        _ => Ok(site.arena.size),
    }
}

/// The fastest speed limit a config may set, m/s: far above any ground robot it drives.
const MAX_SPEED: f64 = 10.0;

impl BridgeConfig {
    /// Read and validate a file.
    pub fn load(path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Read { path: path.into(), source })?;
        Self::parse(&text, path)
    }

    /// Parse and validate `text` (the contents of `path`, which errors name).
    pub fn parse(text: &str, path: &std::path::Path) -> Result<Self, ConfigError> {
        let parse = |e| ConfigError::Parse { path: path.into(), source: Box::new(e) };
        let mut cfg: Self = toml::from_str(text).map_err(parse)?;
        if let Some(site) = cfg.limits.site.clone() {
            let site = path.parent().unwrap_or(std::path::Path::new("")).join(site);
            let table: toml::Table = toml::from_str(text).map_err(parse)?;
            let sized = table.get("limits").and_then(|l| l.get("arena_size")).is_some();
            cfg.limits.arena_size = site_arena(&site, sized.then_some(cfg.limits.arena_size))?;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// The configured ROS 2 distribution must be the one ros2-client was built for.
    #[cfg(feature = "ros2")]
    fn check_distro(&self) -> Result<(), ConfigError> {
        let compiled = ros2_client::COMPILED_ROS_DISTRO.as_str();
        if self.ros.distro != compiled {
            return Err(ConfigError::Invalid {
                key: "ros.distro".into(),
                why: format!(
                    "= {:?}, but this build speaks ROS 2 {compiled}; set distro = \"{compiled}\" \
                     or rebuild ros2-client with the `{}` feature",
                    self.ros.distro, self.ros.distro
                ),
            });
        }
        Ok(())
    }

    /// Without the ROS 2 side there is no distribution to disagree with.
    #[cfg(not(feature = "ros2"))]
    fn check_distro(&self) -> Result<(), ConfigError> {
        Ok(())
    }

    /// Check every value; the first problem is reported by its key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_distro()?;
        if self.ros.domain_id > 232 {
            return Err(ConfigError::Invalid {
                key: "ros.domain_id".into(),
                why: format!("= {} must be 0..=232 (DDS port mapping)", self.ros.domain_id),
            });
        }
        if self.ros.state_depth == 0 {
            return Err(ConfigError::Invalid {
                key: "ros.state_depth".into(),
                why: "must be at least 1".into(),
            });
        }
        positive("ros.discovery_interval", self.ros.discovery_interval, 60.0, "s")?;
        positive("command.rate_hz", self.command.rate_hz, 1000.0, "Hz")?;
        positive("command.max_publish_hz", self.command.max_publish_hz, 1000.0, "Hz")?;
        positive("command.command_timeout", self.command.command_timeout, 60.0, "s")?;
        positive("command.state_timeout", self.command.state_timeout, 60.0, "s")?;
        positive("limits.max_speed", self.limits.max_speed, MAX_SPEED, "m/s")?;
        positive("limits.arena_size", self.limits.arena_size, 10_000.0, "m")?;
        positive("limits.lookahead", self.limits.lookahead, 60.0, "s")?;
        within("command.shutdown_grace", self.command.shutdown_grace, 60.0, "s", true)?;
        within("status.interval", self.status.interval, 3600.0, "s", true)?;
        if !(self.limits.radius >= 0.0 && 2.0 * self.limits.radius < self.limits.arena_size) {
            return Err(ConfigError::Invalid {
                key: "limits.radius".into(),
                why: "must be >= 0 and fit inside the arena".into(),
            });
        }
        for (name, v) in &self.limits.per_robot {
            RobotId::new(name)?;
            positive(&format!("limits.per_robot.{name}"), *v, MAX_SPEED, "m/s")?;
        }
        self.robot_filter()?;
        Ok(())
    }

    /// The namespace filter (pattern + allow-list).
    pub fn robot_filter(&self) -> Result<RobotFilter, ConfigError> {
        let allow = self.ros.allow.iter().map(|s| RobotId::new(s)).collect::<Result<_, _>>()?;
        Ok(RobotFilter::new(&self.ros.namespace_pattern, allow)?.with_listed(self.listed_robots()?))
    }

    /// Robots named in `ros.robots`.
    pub fn listed_robots(&self) -> Result<Vec<RobotId>, ConfigError> {
        Ok(self.ros.robots.iter().map(|s| RobotId::new(s)).collect::<Result<_, _>>()?)
    }

    /// The gate settings for one robot (its own speed limit if it has one).
    pub fn gate_for(&self, id: &RobotId) -> GateConfig {
        let max_speed =
            self.limits.per_robot.get(id.as_str()).copied().unwrap_or(self.limits.max_speed);
        GateConfig {
            mode: self.command.mode,
            command_timeout: Duration::from_secs_f64(self.command.command_timeout),
            state_timeout: Duration::from_secs_f64(self.command.state_timeout),
            period: self.command_period(),
            min_publish_gap: Duration::from_secs_f64(1.0 / self.command.max_publish_hz),
            limits: Limits {
                max_speed,
                arena: Arena { size: self.limits.arena_size },
                radius: self.limits.radius,
                lookahead: self.limits.lookahead,
            },
        }
    }

    /// 1 / rate.
    pub fn command_period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.command.rate_hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_default_and_valid() {
        let c: BridgeConfig = toml::from_str("").unwrap();
        assert_eq!(c, BridgeConfig::default());
        c.validate().unwrap();
        assert!(!c.zenoh.multicast_scouting);
        assert_eq!(c.ros.domain_id, 0);
    }

    #[test]
    fn the_shipped_default_file_is_the_default() {
        let text = include_str!("../../configs/bridge.toml");
        let c: BridgeConfig = toml::from_str(text).unwrap();
        assert_eq!(c, BridgeConfig::default());
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused_by_name() {
        let e = toml::from_str::<BridgeConfig>("[command]\ncomand_timeout = 1.0").unwrap_err();
        assert!(e.to_string().contains("comand_timeout"), "{e}");
        let bad = |t: &str| toml::from_str::<BridgeConfig>(t).unwrap().validate().unwrap_err();
        assert!(bad("[command]\nrate_hz = 0").to_string().contains("command.rate_hz"));
        assert!(bad("[ros]\ndistro = \"jazzy\"").to_string().contains("ros.distro"));
        assert!(bad("[ros]\nrobots = [\"1x\"]").to_string().contains("1x"));
        assert!(bad("[ros]\nnamespace_pattern = \"(\"").to_string().contains("namespace_pattern"));
        assert!(bad("[limits.per_robot]\nrobomaster_1 = -1").to_string().contains("robomaster_1"));
        // Numbers past what a fleet uses (and past what a duration holds) name key and bound.
        for (table, key) in [
            ("ros", "discovery_interval"),
            ("command", "rate_hz"),
            ("command", "command_timeout"),
            ("command", "state_timeout"),
            ("command", "shutdown_grace"),
            ("status", "interval"),
            ("limits", "max_speed"),
            ("limits", "arena_size"),
            ("limits", "lookahead"),
        ] {
            for v in ["1e300", "inf", "nan", "-1.0"] {
                let e = bad(&format!("[{table}]\n{key} = {v}")).to_string();
                assert!(e.contains(&format!("{table}.{key}")) && e.contains("must be"), "{e}");
            }
        }
        let e = bad("[command]\ncommand_timeout = 1e300").to_string();
        assert!(e.ends_with("= 1e300 must be more than 0 and at most 60 s"), "{e}");
        let ok: BridgeConfig = toml::from_str("[status]\ninterval = 0.0").unwrap();
        ok.validate().unwrap();
        let mode: BridgeConfig = toml::from_str("[command]\nmode = \"pos-vel\"").unwrap();
        assert_eq!(mode.command.mode, ControlMode::PosVel);
    }

    #[test]
    fn the_geofence_takes_the_sites_arena() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = dir.path().join("bridge.toml");
        let site = "[arena]\nsize = 5.0\n\n[[places]]\nname = \"charger\"\nat = [0.5, -1.5]\n";
        std::fs::write(dir.path().join("site.toml"), site).unwrap();
        let c = BridgeConfig::parse("[limits]\nsite = \"site.toml\"\n", &cfg).unwrap();
        assert_eq!(c.limits.arena_size, 5.0);
        assert_eq!(c.gate_for(&RobotId::new("robomaster_1").unwrap()).limits.arena.size, 5.0);
        let agree = BridgeConfig::parse("[limits]\nsite = \"site.toml\"\narena_size = 5.0\n", &cfg);
        assert_eq!(agree.unwrap().limits.arena_size, 5.0);
        let e = |t: &str| BridgeConfig::parse(t, &cfg).unwrap_err().to_string();
        let differ = e("[limits]\nsite = \"site.toml\"\narena_size = 3.8\n");
        assert!(differ.contains("5 m arena") && differ.contains("drop `arena_size`"), "{differ}");
        let missing = e("[limits]\nsite = \"nowhere.toml\"\n");
        assert!(
            missing.contains("nowhere.toml") && missing.contains("cannot be read"),
            "{missing}"
        );
        std::fs::write(dir.path().join("site.toml"), "[arena]\nsise = 5.0\n").unwrap();
        let typo = e("[limits]\nsite = \"site.toml\"\n");
        assert!(typo.contains("not a site file") && typo.contains("sise"), "{typo}");
    }

    #[test]
    fn the_shipped_site_is_a_site_for_the_bridge() {
        let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/bridge.toml");
        let c = BridgeConfig::parse("[limits]\nsite = \"site.toml\"\n", &here).unwrap();
        assert_eq!(c.limits.arena_size, 3.8);
    }

    #[test]
    fn per_robot_speed_limits_override() {
        let c: BridgeConfig = toml::from_str("[limits.per_robot]\nrobomaster_2 = 0.2").unwrap();
        let id = |s| RobotId::new(s).unwrap();
        assert_eq!(c.gate_for(&id("robomaster_2")).limits.max_speed, 0.2);
        assert_eq!(c.gate_for(&id("robomaster_1")).limits.max_speed, 0.5);
    }
}
