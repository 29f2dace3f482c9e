//! A process's connection to one HINT domain: its iceoryx2 node.

use crate::domain::BusConfig;
use crate::open::{open_topic, TopicServices};
use crate::{BusError, Domain, Ipc, TopicPublisher, TopicSubscriber};
use hint_msgs::{graph, BlimpId, Message, Topic};
use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeBuilder, NodeState, NodeView};
use iceoryx2::prelude::{
    CallbackProgression, FileName, FilePath, NodeName, SemanticString, WaitSet, WaitSetBuilder,
};
use std::cell::Cell;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// How often [`Bus::maintain`] looks for dead nodes. A dead node is only
/// found when someone looks; once a second bounds how long a dead publisher
/// goes unreported (the radio's watchdog bound is 100 ms on data age, this is
/// for the "dead upstream node" signal and for freeing slots).
pub const CLEANUP_PERIOD: Duration = Duration::from_secs(1);

/// One node of the lab as `Node::list` sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeSummary {
    pub name: Option<String>,
    pub pid: Option<i64>,
    pub alive: bool,
}

pub struct Bus {
    domain: Domain,
    /// The blimp this process serves: its per-blimp topics are this blimp's.
    blimp: BlimpId,
    node: Node<Ipc>,
    node_name: String,
    /// The processes of `hint_msgs::graph` this node is (the radio's node
    /// is both `hint-radio run` and `hint-radio estop`; the bridge's
    /// `hint-bridge-in` is `hint-bridge`). Empty for a node the table does
    /// not know (a test's, a benchmark's): its ports are not checked.
    graph: Vec<&'static graph::Process>,
    config: Config,
    last_cleanup: Cell<Instant>,
}

impl Bus {
    /// Creates this process's node in the configured domain and cleans up
    /// what dead predecessors left.
    pub fn open(config: &BusConfig) -> Result<Self, BusError> {
        let domain = config.resolve_domain()?;
        let blimp = config.resolve_blimp()?;
        let mut iox_config = match &config.iceoryx2_config {
            Some(path) => {
                let err = |cause: String| BusError::Config {
                    path: path.display().to_string(),
                    cause,
                };
                let file = FilePath::new(path.as_os_str().as_encoded_bytes())
                    .map_err(|e| err(format!("{e:?}")))?;
                Config::from_file(&file).map_err(|e| err(format!("{e:?}")))?
            }
            None => Config::default(),
        };
        iox_config.global.prefix =
            FileName::new(domain.prefix().as_bytes()).map_err(|_| BusError::InvalidDomain {
                domain: domain.name().to_string(),
                why: "it does not make a valid file name",
            })?;
        let name: NodeName =
            config
                .node_name
                .as_str()
                .try_into()
                .map_err(|_| BusError::InvalidNodeName {
                    name: config.node_name.clone(),
                })?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&iox_config)
            .create::<Ipc>()
            .map_err(|e| BusError::NodeCreation {
                name: config.node_name.clone(),
                domain: domain.name().to_string(),
                cause: format!("{e:?}"),
            })?;
        let graph = graph::PROCESSES
            .iter()
            .filter(|p| {
                let b = p.binary();
                config.node_name == b
                    || config
                        .node_name
                        .strip_prefix(b)
                        .is_some_and(|rest| rest.starts_with('-'))
            })
            .collect();
        let bus = Self {
            domain,
            blimp,
            node,
            node_name: config.node_name.clone(),
            graph,
            config: iox_config,
            last_cleanup: Cell::new(Instant::now()),
        };
        bus.cleanup_dead_nodes();
        // Installs iceoryx2's SIGINT/SIGTERM handler now (it is set up on
        // first use): without it a supervisor's SIGTERM kills the process
        // on the spot, like SIGKILL, and its shared memory stays behind.
        let _ = bus.stop_requested();
        info!(domain = %bus.domain, node = %config.node_name, prefix = %bus.domain.prefix(),
            blimp = %bus.blimp, "joined the bus");
        Ok(bus)
    }

    /// True once SIGINT or SIGTERM arrived. Loops check it at least once
    /// per wait timeout and return, so the ports drop and nothing of this
    /// process stays in shared memory. (A WaitSet returns by itself.)
    pub fn stop_requested(&self) -> bool {
        self.node.wait(Duration::ZERO).is_err()
    }

    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The iceoryx2 node, for what this crate does not wrap.
    pub fn node(&self) -> &Node<Ipc> {
        &self.node
    }

    /// The blimp whose per-blimp topics [`Self::publisher`] and
    /// [`Self::subscriber`] open.
    pub fn blimp(&self) -> &BlimpId {
        &self.blimp
    }

    /// A publisher on `topic`; a per-blimp topic is this process's blimp's.
    pub fn publisher<T: Message>(&self, topic: &Topic<T>) -> Result<TopicPublisher<T>, BusError> {
        self.publisher_for(topic, &self.blimp)
    }

    /// A subscriber on `topic`; a per-blimp topic is this process's blimp's.
    pub fn subscriber<T: Message>(&self, topic: &Topic<T>) -> Result<TopicSubscriber<T>, BusError> {
        self.subscriber_for(topic, &self.blimp)
    }

    /// A publisher on `blimp`'s `topic`, for a process that serves several
    /// blimps (the simulated world, mocap, the cue router, the monitor).
    pub fn publisher_for<T: Message>(
        &self,
        topic: &Topic<T>,
        blimp: &BlimpId,
    ) -> Result<TopicPublisher<T>, BusError> {
        let dir = graph::Direction::Publishes;
        self.open_port(topic, blimp, dir, TopicPublisher::open)
    }

    /// A subscriber on `blimp`'s `topic`.
    pub fn subscriber_for<T: Message>(
        &self,
        topic: &Topic<T>,
        blimp: &BlimpId,
    ) -> Result<TopicSubscriber<T>, BusError> {
        let dir = graph::Direction::Subscribes;
        self.open_port(topic, blimp, dir, TopicSubscriber::open)
    }

    /// Opens `blimp`'s `topic` for a port the graph lists for this process,
    /// and the port on it.
    fn open_port<T: Message, P>(
        &self,
        topic: &Topic<T>,
        blimp: &BlimpId,
        dir: graph::Direction,
        port: impl FnOnce(&Node<Ipc>, &Topic<T>, TopicServices<T>) -> Result<P, BusError>,
    ) -> Result<P, BusError> {
        self.check_port(topic.name, dir)?;
        port(&self.node, topic, open_topic(&self.node, topic, blimp)?)
    }

    /// Refuses a port the graph does not list for this process.
    fn check_port(&self, topic: &'static str, dir: graph::Direction) -> Result<(), BusError> {
        let listed = |p: &&graph::Process| {
            p.ports(dir)
                .iter()
                .any(|port| *port == graph::EVERY_TOPIC || *port == topic)
        };
        if self.graph.is_empty() || self.graph.iter().any(listed) {
            return Ok(());
        }
        Err(BusError::PortNotInGraph {
            node: self.node_name.clone(),
            verb: match dir {
                graph::Direction::Publishes => "publish",
                graph::Direction::Subscribes => "subscribe to",
            },
            topic,
        })
    }

    /// A WaitSet for waiting on several topics (attach subscribers with
    /// `attach_notification`, a tick with `attach_interval`). It returns on
    /// SIGINT/SIGTERM, so a service stopped by its supervisor drops its ports
    /// and leaves nothing behind.
    pub fn waitset(&self) -> Result<WaitSet<Ipc>, BusError> {
        WaitSetBuilder::new()
            .create::<Ipc>()
            .map_err(|e| BusError::WaitSet {
                cause: format!("{e:?}"),
            })
    }

    /// Removes the resources of nodes whose process died, which also sends
    /// "publisher died" to the listeners of their topics. Returns how many.
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.last_cleanup.set(Instant::now());
        let state = self.node.try_cleanup_dead_nodes();
        if state.cleanups > 0 {
            info!(domain = %self.domain, cleaned = state.cleanups, "removed dead nodes' resources");
        }
        if state.failed_cleanups > 0 {
            warn!(domain = %self.domain, failed = state.failed_cleanups,
                "could not remove some dead nodes' resources (permissions, or another process is at it)");
        }
        state.cleanups
    }

    /// Call on every loop iteration: runs [`Self::cleanup_dead_nodes`] once per [`CLEANUP_PERIOD`].
    pub fn maintain(&self) -> u64 {
        if self.last_cleanup.get().elapsed() >= CLEANUP_PERIOD {
            self.cleanup_dead_nodes()
        } else {
            0
        }
    }

    /// Every node of this domain, alive or dead (for the monitor and tests).
    pub fn list_nodes(&self) -> Vec<NodeSummary> {
        let mut out = Vec::new();
        let result = Node::<Ipc>::list(&self.config, |state| {
            let (details, alive) = match &state {
                NodeState::Alive(v) => (v.details().clone(), true),
                NodeState::Dead(v) => (v.details().clone(), false),
                NodeState::Inaccessible(_) | NodeState::Undefined(_) => (None, false),
            };
            out.push(NodeSummary {
                name: details.as_ref().map(|d| d.name().to_string()),
                pid: match &state {
                    NodeState::Alive(v) => v.id().pid::<Ipc>().ok().map(|p| p.value() as i64),
                    NodeState::Dead(v) => v.id().pid::<Ipc>().ok().map(|p| p.value() as i64),
                    _ => None,
                },
                alive,
            });
            CallbackProgression::Continue
        });
        if let Err(e) = result {
            warn!(domain = %self.domain, cause = ?e, "listing nodes failed");
        }
        out
    }

    /// Cleans up every dead node of `domain` and leaves: what a launcher
    /// runs after a lab session (or a test after SIGKILLing children) so no
    /// stale shared memory stays behind. Returns the files still left.
    ///
    /// iceoryx2 keeps one small segment per domain (`…node.<version>.global_mgmt`,
    /// a node counter) on purpose, even when every node has gone. When no
    /// other node of the domain is alive, the sweep removes it too. A process
    /// that joins the domain during the sweep could race that removal, so run
    /// it only when the domain is meant to be stopped.
    pub fn sweep(domain: &Domain) -> Result<Vec<std::path::PathBuf>, BusError> {
        let (config, others_alive) = {
            let bus = Self::open(&BusConfig::with_fixed_domain(SWEEP_NODE, domain))?;
            bus.cleanup_dead_nodes();
            let others_alive = bus
                .list_nodes()
                .iter()
                .filter(|n| n.alive && n.name.as_deref() != Some(SWEEP_NODE))
                .count();
            (bus.config.clone(), others_alive)
        };
        if others_alive == 0 {
            // SAFETY: no other node of this domain is alive (checked just
            // above); see the doc comment for the start-up race.
            if let Err(e) = unsafe { iceoryx2::testing::remove_global_mgmt_segment::<Ipc>(&config) }
            {
                warn!(domain = %domain, cause = ?e, "could not remove the domain's management segment");
            }
        }
        Ok(crate::stale_files(domain))
    }
}

/// One turn of a service loop: waits on `waitset` until something attached
/// wakes it or `timeout` passes, then runs `on_wake` once (also on a
/// timeout, so a loop can drain ports it did not attach). Ok(false) when
/// SIGINT or SIGTERM asks the service to stop (another signal that cuts the
/// wait short is no reason to); `on_wake`'s first error ends
/// the wait and is returned.
pub fn serve_once<E: From<BusError>>(
    waitset: &WaitSet<Ipc>,
    timeout: Duration,
    mut on_wake: impl FnMut() -> Result<(), E>,
) -> Result<bool, E> {
    use iceoryx2::waitset::WaitSetRunResult;
    let mut failure = None;
    let outcome = waitset.wait_and_process_once_with_timeout(
        |_| match on_wake() {
            Ok(()) => CallbackProgression::Continue,
            Err(e) => {
                failure = Some(e);
                CallbackProgression::Stop
            }
        },
        timeout,
    );
    if let Some(e) = failure {
        return Err(e);
    }
    match outcome {
        Ok(WaitSetRunResult::TerminationRequest) => Ok(false),
        // Any signal that interrupts the wait (SIGCONT after a SIGSTOP, a
        // SIGWINCH), not only SIGINT: go on. A SIGINT or SIGTERM is seen
        // by the next wait's own check, and by `Bus::stop_requested`.
        Ok(WaitSetRunResult::Interrupt) => Ok(true),
        Ok(_) => Ok(true),
        Err(e) => Err(BusError::WaitSet {
            cause: format!("{e:?}"),
        }
        .into()),
    }
}

/// The node name of [`Bus::sweep`], told apart from the nodes it sweeps.
const SWEEP_NODE: &str = "hint-sweep";
