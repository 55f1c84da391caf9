//! The ROS 2 side, over ros2-client (RustDDS; no ROS installation): a DDS participant, nodes,
//! Freyja's topics with Freyja's QoS, and robot discovery from the DDS graph.

use ros2_client::{
    qos::{Durability, History, WhenFull},
    Context, ContextOptions, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};

use crate::msg::FreyjaType;
use crate::names::{RobotId, CURRENT_STATE};

/// Why a ROS 2 entity could not be created.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// The DDS participant did not start.
    #[error("cannot start DDS on domain {domain}: {why}")]
    Context { domain: u16, why: String },
    /// A node, topic, reader or writer could not be created.
    #[error("cannot create ROS 2 {what}: {why}")]
    Create { what: String, why: String },
}

/// Freyja's QoS for current_state and reference_state: RELIABLE, VOLATILE, KEEP_LAST depth 1.
/// A best-effort writer would not match Freyja's reliable reference reader.
pub fn freyja_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Start a DDS participant on `domain`.
pub fn open_context(domain: u16) -> Result<Context, RosError> {
    Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(|e| RosError::Context { domain, why: format!("{e:?}") })
}

/// A node `ns/name` (no rosout, no parameter services: the bridge needs neither).
pub fn new_node(ctx: &Context, ns: &str, name: &str) -> Result<Node, RosError> {
    let what = || format!("node {ns}/{name}");
    let node_name = NodeName::new(ns, name)
        .map_err(|e| RosError::Create { what: what(), why: e.to_string() })?;
    let opts = NodeOptions::new().enable_rosout(false).start_parameter_services(false);
    ctx.new_node(node_name, opts).map_err(|e| RosError::Create { what: what(), why: e.to_string() })
}

fn topic<M: FreyjaType>(
    node: &mut Node,
    robot: &RobotId,
    suffix: &str,
    qos: &QosProfile,
) -> Result<ros2_client::dds::rustdds::Topic, RosError> {
    let what = || format!("topic {}/{suffix}", robot.namespace());
    let name = Name::new(&robot.namespace(), suffix)
        .map_err(|e| RosError::Create { what: what(), why: e.to_string() })?;
    node.create_topic(&name, M::type_name(), qos)
        .map_err(|e| RosError::Create { what: what(), why: format!("{e:?}") })
}

/// A writer on `/<robot>/<suffix>` with `qos`.
pub fn publisher<M: FreyjaType + serde::Serialize>(
    node: &mut Node,
    robot: &RobotId,
    suffix: &str,
    qos: QosProfile,
) -> Result<Publisher<M>, RosError> {
    let t = topic::<M>(node, robot, suffix, &qos)?;
    node.create_publisher(&t, Some(qos)).map_err(|e| RosError::Create {
        what: format!("publisher {}/{suffix}", robot.namespace()),
        why: format!("{e:?}"),
    })
}

/// A reader on `/<robot>/<suffix>` with `qos`.
pub fn subscription<M: FreyjaType + 'static>(
    node: &mut Node,
    robot: &RobotId,
    suffix: &str,
    qos: QosProfile,
) -> Result<Subscription<M>, RosError> {
    let t = topic::<M>(node, robot, suffix, &qos)?;
    node.create_subscription(&t, Some(qos)).map_err(|e| RosError::Create {
        what: format!("subscription {}/{suffix}", robot.namespace()),
        why: format!("{e:?}"),
    })
}

/// Robots seen in the DDS graph: every `rt/<ns>/current_state` topic of Freyja's type.
pub fn discovered_robots(ctx: &Context) -> Vec<RobotId> {
    let want_type = crate::msg::CurrentState::type_name().dds_msg_type();
    let mut out: Vec<RobotId> = ctx
        .discovered_topics()
        .into_iter()
        .filter(|t| t.type_name == want_type)
        .filter_map(|t| {
            let (id, suffix) = RobotId::from_dds_topic(&t.name)?;
            (suffix == CURRENT_STATE).then_some(id)
        })
        .collect();
    out.sort();
    out.dedup();
    out
}
