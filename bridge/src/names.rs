//! Robot identities and the names derived from them: ROS topics (`/robomaster_1/current_state`)
//! and Zenoh keys (the same without the leading slash, as zenoh-bridge-ros2dds maps them).

use std::fmt;

use regex::Regex;

/// ROS topic suffix a Freyja robot publishes its state on.
pub const CURRENT_STATE: &str = "current_state";
/// ROS topic suffix a Freyja robot follows references on.
pub const REFERENCE_STATE: &str = "reference_state";

/// A robot, named by its ROS namespace without slashes (`robomaster_1`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RobotId(String);

/// Why a robot name was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum NameError {
    /// Not a single ROS name segment.
    #[error(
        "robot namespace `{0}` is not a valid ROS name segment: use letters, digits and single \
         underscores, starting with a letter (e.g. robomaster_1)"
    )]
    Invalid(String),
    /// The namespace pattern is not a regular expression.
    #[error("namespace_pattern `{pattern}` is not a valid regular expression: {why}")]
    Pattern { pattern: String, why: String },
}

impl RobotId {
    /// Accept `robomaster_1` or `/robomaster_1`.
    pub fn new(ns: &str) -> Result<Self, NameError> {
        let s = ns.strip_prefix('/').unwrap_or(ns);
        let mut chars = s.chars();
        let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic());
        let rest_ok = s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !first_ok || !rest_ok || s.contains("__") || s.ends_with('_') {
            return Err(NameError::Invalid(ns.to_string()));
        }
        Ok(Self(s.to_string()))
    }

    /// The namespace without slashes.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The ROS namespace, with its leading slash.
    pub fn namespace(&self) -> String {
        format!("/{}", self.0)
    }

    /// Zenoh key for a topic suffix: `robomaster_1/current_state`.
    pub fn key(&self, suffix: &str) -> String {
        format!("{}/{suffix}", self.0)
    }

    /// Split a Zenoh key `ns/suffix` into robot and suffix (`None` if it is not of that form).
    pub fn from_key(key: &str) -> Option<(Self, &str)> {
        let (ns, suffix) = key.split_once('/')?;
        if suffix.contains('/') {
            return None;
        }
        Some((Self::new(ns).ok()?, suffix))
    }

    /// Parse a DDS topic name `rt/ns/suffix`.
    pub fn from_dds_topic(topic: &str) -> Option<(Self, &str)> {
        Self::from_key(topic.strip_prefix("rt/")?)
    }
}

impl fmt::Display for RobotId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Which namespaces are bridged: those matching the pattern, narrowed by an allow-list.
#[derive(Debug, Clone)]
pub struct RobotFilter {
    pattern: Regex,
    allow: Vec<RobotId>,
    listed: Vec<RobotId>,
}

impl RobotFilter {
    /// `pattern` must match the whole namespace (it is anchored); an empty `allow` allows all.
    pub fn new(pattern: &str, allow: Vec<RobotId>) -> Result<Self, NameError> {
        let anchored = format!("^(?:{pattern})$");
        let pattern = Regex::new(&anchored)
            .map_err(|e| NameError::Pattern { pattern: pattern.to_string(), why: e.to_string() })?;
        Ok(Self { pattern, allow, listed: Vec::new() })
    }

    /// Robots named explicitly in the config are admitted even if the pattern does not match.
    pub fn with_listed(mut self, listed: Vec<RobotId>) -> Self {
        self.listed = listed;
        self
    }

    /// True when this robot may be bridged.
    pub fn admits(&self, id: &RobotId) -> bool {
        (self.pattern.is_match(id.as_str()) || self.listed.contains(id)) && self.allow_listed(id)
    }

    /// True when the allow-list names this robot (explicit robots bypass the pattern).
    pub fn allow_listed(&self, id: &RobotId) -> bool {
        self.allow.is_empty() || self.allow.contains(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_keys() {
        let id = RobotId::new("/robomaster_1").unwrap();
        assert_eq!(id.as_str(), "robomaster_1");
        assert_eq!(id.namespace(), "/robomaster_1");
        assert_eq!(id.key(CURRENT_STATE), "robomaster_1/current_state");
        assert_eq!(RobotId::from_key("robomaster_2/reference_state").unwrap().1, REFERENCE_STATE);
        assert!(RobotId::from_key("a/b/c").is_none());
        assert_eq!(
            RobotId::from_dds_topic("rt/robomaster_7/current_state").unwrap().0.as_str(),
            "robomaster_7"
        );
        for bad in ["", "1abc", "a b", "a__b", "a_", "a/b"] {
            assert!(RobotId::new(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn filter_is_anchored_and_narrowed() {
        let f = RobotFilter::new(r"robomaster_\d+", vec![]).unwrap();
        let id = |s| RobotId::new(s).unwrap();
        assert!(f.admits(&id("robomaster_12")));
        assert!(!f.admits(&id("robomaster_x")));
        assert!(!f.admits(&id("my_robomaster_1")));
        let f = RobotFilter::new(r"robomaster_\d+", vec![id("robomaster_2")]).unwrap();
        assert!(f.admits(&id("robomaster_2")));
        assert!(!f.admits(&id("robomaster_3")));
        let f = RobotFilter::new(r"robomaster_\d+", vec![]).unwrap().with_listed(vec![id("tb3")]);
        assert!(f.admits(&id("tb3")) && !f.admits(&id("tb4")));
        let e = RobotFilter::new("(", vec![]).unwrap_err();
        assert!(e.to_string().contains("namespace_pattern"));
    }
}
