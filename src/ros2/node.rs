//! The node: one DDS participant in `ROS_DOMAIN_ID`'s domain, one ROS 2 node in a namespace,
//! typed publishers that also record into MCAP when asked.
//!
//! Other subsystems (the grid-SLAM map, ...) publish through the same API:
//! ```no_run
//! # fn main() -> khepera::ros2::Result<()> {
//! use khepera::ros2::{msg, qos, Ros2Node};
//! let mut node = Ros2Node::new("khepera_slam", "k1", None)?;
//! let map = node.publisher::<msg::OccupancyGrid>("map", &qos::latched())?;
//! map.publish(msg::OccupancyGrid::default())?;
//! node.finish()?;
//! # Ok(()) }
//! ```

use std::path::Path;
use std::sync::{Arc, Mutex};

use ros2_client::dds::{Context, ContextOptions, Node, Publisher, Subscription};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, QosProfile};

use super::error::{Result, Ros2Error};
use super::msg::{RosMessage, Time};
use super::record::{encode_cdr, Recorder};

/// The DDS domain ROS 2 would use: `ROS_DOMAIN_ID`, 0 when unset or empty.
pub fn domain_from_env() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => v
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(Ros2Error::Domain(v)),
        Err(_) => Ok(0),
    }
}

/// A namespace as ROS 2 writes it: `k1`, `/k1` and `/k1/` are all `/k1`; empty is `/`.
pub fn normalise_namespace(namespace: &str) -> Result<String> {
    let trimmed = namespace.trim_matches('/');
    let bad = |problem: &str| Ros2Error::Name {
        name: namespace.into(),
        problem: problem.into(),
    };
    if trimmed.is_empty() {
        return Ok("/".into());
    }
    for token in trimmed.split('/') {
        if token.is_empty() {
            return Err(bad("empty path segment"));
        }
        if !token.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
            return Err(bad("each segment starts with a letter or _"));
        }
        if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') || token.contains("__") {
            return Err(bad("only letters, digits and single _ are allowed"));
        }
    }
    Ok(format!("/{trimmed}"))
}

/// A topic's absolute name: `topic` if it starts with `/`, else under `namespace`.
pub fn resolve_topic(namespace: &str, topic: &str) -> String {
    if topic.starts_with('/') {
        topic.to_string()
    } else if namespace == "/" {
        format!("/{topic}")
    } else {
        format!("{namespace}/{topic}")
    }
}

/// A ROS 2 node with an optional MCAP recording of everything it publishes.
pub struct Ros2Node {
    node: Node,
    namespace: String,
    recorder: Option<Arc<Mutex<Recorder>>>,
    _context: Context,
}

impl std::fmt::Debug for Ros2Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Node")
            .field("namespace", &self.namespace)
            .field("recording", &self.recorder.is_some())
            .finish()
    }
}

fn create_error(what: &str) -> impl Fn(&dyn std::fmt::Display) -> Ros2Error + '_ {
    move |e| Ros2Error::Create {
        what: what.to_string(),
        problem: e.to_string(),
    }
}

impl Ros2Node {
    /// Joins `ROS_DOMAIN_ID`'s domain as node `name` in `namespace`, recording to `record` (an
    /// `.mcap` file, truncated) when given.
    pub fn new(name: &str, namespace: &str, record: Option<&Path>) -> Result<Ros2Node> {
        let namespace = normalise_namespace(namespace)?;
        let domain = domain_from_env()?;
        let context = Context::with_options(ContextOptions::new().domain_id(domain))
            .map_err(|e| create_error("the DDS participant")(&format!("{e:?}")))?;
        let node_name = NodeName::new(&namespace, name).map_err(|e| Ros2Error::Name {
            name: name.into(),
            problem: e.to_string(),
        })?;
        let node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| create_error("the node")(&format!("{e:?}")))?;
        let recorder = match record {
            Some(path) => Some(Arc::new(Mutex::new(Recorder::create(path)?))),
            None => None,
        };
        Ok(Ros2Node {
            node,
            namespace,
            recorder,
            _context: context,
        })
    }

    /// The node's namespace (`/` or `/k1`).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// `topic`'s absolute name in this node's namespace.
    pub fn resolve(&self, topic: &str) -> String {
        resolve_topic(&self.namespace, topic)
    }

    fn topic<M: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<(String, ros2_client::dds::rustdds::Topic)> {
        let full = self.resolve(topic);
        let name = Name::parse(&full).map_err(|e| Ros2Error::Name {
            name: full.clone(),
            problem: e.to_string(),
        })?;
        let t = self
            .node
            .create_topic(&name, MessageTypeName::new(M::PACKAGE, M::NAME), qos)
            .map_err(|e| create_error(&full)(&format!("{e:?}")))?;
        Ok((full, t))
    }

    /// A publisher of `M` on `topic` (relative to the namespace unless it starts with `/`).
    pub fn publisher<M: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<TopicPublisher<M>> {
        let (full, t) = self.topic::<M>(topic, qos)?;
        let publisher = self
            .node
            .create_publisher::<M>(&t, Some(qos.clone()))
            .map_err(|e| create_error(&full)(&format!("{e:?}")))?;
        let record = match &self.recorder {
            Some(r) => {
                let channel = r
                    .lock()
                    .map_err(|_| create_error(&full)(&"the recorder's lock is poisoned"))?
                    .channel::<M>(&full)?;
                Some((r.clone(), channel))
            }
            None => None,
        };
        Ok(TopicPublisher {
            publisher,
            record,
            topic: full,
        })
    }

    /// A subscription to `M` on `topic`; read it with [`Subscription::take`].
    pub fn subscription<M>(&mut self, topic: &str, qos: &QosProfile) -> Result<Subscription<M>>
    where
        M: RosMessage + serde::de::DeserializeOwned + 'static,
    {
        let (full, t) = self.topic::<M>(topic, qos)?;
        self.node
            .create_subscription::<M>(&t, Some(qos.clone()))
            .map_err(|e| create_error(&full)(&format!("{e:?}")))
    }

    /// Closes the recording (writes the MCAP summary); returns the messages recorded.
    pub fn finish(self) -> Result<u32> {
        let Some(recorder) = self.recorder else {
            return Ok(0);
        };
        let recorder = Arc::try_unwrap(recorder)
            .map_err(|_| Ros2Error::Record {
                path: "the recording".into(),
                problem: "a publisher is still alive".into(),
            })?
            .into_inner()
            .map_err(|_| Ros2Error::Record {
                path: "the recording".into(),
                problem: "the recorder's lock is poisoned".into(),
            })?;
        recorder.finish()
    }
}

/// A typed publisher; each message also goes into the recording, if any.
pub struct TopicPublisher<M: RosMessage> {
    publisher: Publisher<M>,
    record: Option<(Arc<Mutex<Recorder>>, u16)>,
    topic: String,
}

impl<M: RosMessage> TopicPublisher<M> {
    /// The absolute topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Publishes `message` (and records it, stamped now). Only recording errors are returned; a
    /// sample the middleware refuses is logged as a warning.
    pub fn publish(&self, message: M) -> Result<()> {
        if let Some((recorder, channel)) = &self.record {
            let cdr = encode_cdr(&message)?;
            let mut r = recorder.lock().map_err(|_| Ros2Error::Record {
                path: self.topic.clone(),
                problem: "the recorder's lock is poisoned".into(),
            })?;
            r.write(*channel, Time::now().nanos(), &cdr)?;
        }
        // A full reliable window (a slow reader) or a closing participant costs this sample,
        // not the robot loop: said on stderr, never silent.
        if let Err(e) = self.publisher.publish(message) {
            log::warn!("publishing on {}: {e:?}", self.topic);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces_normalise_to_one_leading_slash() {
        for (given, expected) in [("", "/"), ("/", "/"), ("k1", "/k1"), ("/k1/", "/k1")] {
            assert_eq!(normalise_namespace(given).unwrap(), expected, "{given:?}");
        }
        assert_eq!(normalise_namespace("fleet/_k2").unwrap(), "/fleet/_k2");
    }

    #[test]
    fn malformed_namespaces_say_what_is_wrong() {
        for (given, problem) in [
            ("9k", "starts with a letter"),
            ("a//b", "empty path segment"),
            ("k-1", "only letters"),
            ("k__1", "only letters"),
            ("k 1", "only letters"),
        ] {
            let message = normalise_namespace(given).unwrap_err().to_string();
            assert!(message.contains(given), "{given:?}: {message}");
            assert!(message.contains(problem), "{given:?}: {message}");
        }
    }
}
