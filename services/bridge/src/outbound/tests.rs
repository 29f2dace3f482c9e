//! The outbound loop in-process: a private domain, a mock clock, and an
//! outlet that records what would go on Zenoh.

use super::*;
use crate::config::BridgeConfig;
use crate::envelope;
use crate::ports::{open_ports, Side};
use hint_bus::TopicPublisher;
use hint_msgs::{topics, BlimpId, DirectionalHint, HintSource, Label};
use hint_service::testing::TestDomain;
use hint_service::{Clock, Harness, MockClock};
use std::cell::RefCell;

const ORIGIN: u64 = 0xb71d;

/// Records every put; `peers` is what Zenoh would report.
#[derive(Default)]
struct Recorder {
    puts: RefCell<Vec<(usize, Vec<u8>)>>,
    peers: RefCell<BTreeSet<String>>,
}

impl Outlet for &Recorder {
    fn put(&self, index: usize, _stream: &str, bytes: Vec<u8>, counters: &StreamCounters) {
        counters.sent.bump();
        self.puts.borrow_mut().push((index, bytes));
    }

    fn peers(&self) -> BTreeSet<String> {
        self.peers.borrow().clone()
    }
}

/// One route: spoken and pointed cues go out.
fn routes() -> Vec<Route> {
    let config: BridgeConfig = hint_runtime::parse_toml(
        "key_prefix = \"hint/lab\"\n[[forward]]\ntopic = \"hint/cue/direction\"\ndirection = \"out\"\n",
    )
    .unwrap();
    config.routes(&BlimpId::default_blimp()).unwrap()
}

fn cue(hint_id: u64) -> DirectionalHint {
    let label = Label::new("decoder", "test").unwrap();
    DirectionalHint::new(
        HintSource::Voice,
        label,
        hint_id,
        [0.0, 1.0],
        [0.0, 0.0],
        0.0,
        1.0,
    )
}

/// The outbound side of a bridge whose own inbound publisher is `own`.
struct Bridge<'a> {
    harness: Harness<Outbound<'a, &'a Recorder>>,
}

impl<'a> Bridge<'a> {
    fn open(
        domain: &TestDomain,
        routes: &'a [Route],
        own: &'a [Option<u64>],
        counters: &'a BridgeCounters,
        ended: &'a AtomicBool,
        recorder: &'a Recorder,
    ) -> Self {
        let clock = MockClock::default();
        let ports = Sources(open_ports(domain.service(), routes, Side::Sources).unwrap());
        let every = Duration::from_secs(10);
        let now = clock.now_ns();
        let outbound = Outbound::new(routes, recorder, own, ORIGIN, counters, ended, every, now);
        Self {
            harness: Harness::new(outbound, ports, clock),
        }
    }
}

#[test]
fn a_local_cue_goes_out_wrapped_and_what_the_bridge_published_itself_never_does() {
    let domain = TestDomain::new("hint-bridge-out", "bridge-out");
    let routes = routes();
    // The bridge's inbound side: a publisher on another node whose id the
    // outbound side knows as its own.
    let inbound_bus = domain.another("hint-bridge-in");
    let inbound: TopicPublisher<DirectionalHint> =
        inbound_bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
    let own = [Some(inbound.publisher_id())];
    let counters = BridgeCounters::new(routes.iter().map(|r| r.stream.clone()));
    let (ended, recorder) = (AtomicBool::new(false), Recorder::default());
    let mut bridge = Bridge::open(&domain, &routes, &own, &counters, &ended, &recorder);
    let person = domain.test().publisher(&topics::DIRECTIONAL_HINT).unwrap();

    person
        .publish_stamped(cue(7), bridge.harness.clock.now_ns())
        .unwrap();
    bridge.harness.step(Duration::from_millis(1)).unwrap();
    let puts = recorder.puts.take();
    assert_eq!(puts.len(), 1, "the person's cue goes out once");
    let (index, bytes) = &puts[0];
    assert_eq!(*index, 0);
    assert_eq!(envelope::origin(bytes), Some(ORIGIN));
    let sent: DirectionalHint = envelope::decode(bytes).unwrap();
    assert_eq!(sent.hint_id, 7);
    assert_eq!(sent.direction, [0.0, 1.0]);

    inbound.publish(cue(8)).unwrap();
    bridge.harness.step(Duration::from_millis(1)).unwrap();
    assert!(recorder.puts.borrow().is_empty(), "an echo went back out");
    assert_eq!(counters.stream(0).not_echoed.get(), 1);
    assert_eq!(counters.stream(0).sent.get(), 1);
}

#[test]
fn the_tick_looks_at_the_peers_and_an_ended_inbound_side_ends_the_loop() {
    let domain = TestDomain::new("hint-bridge-out", "bridge-tick");
    let routes = routes();
    let own = [None];
    let counters = BridgeCounters::new(routes.iter().map(|r| r.stream.clone()));
    let (ended, recorder) = (AtomicBool::new(false), Recorder::default());
    let mut bridge = Bridge::open(&domain, &routes, &own, &counters, &ended, &recorder);

    recorder.peers.borrow_mut().insert("peer-a".into());
    bridge.harness.step(Duration::ZERO).unwrap();
    assert_eq!(
        bridge.harness.service.peer_count(),
        1,
        "peers are looked at on the first tick"
    );
    recorder.peers.borrow_mut().insert("peer-b".into());
    bridge.harness.step(TICK).unwrap();
    assert_eq!(
        bridge.harness.service.peer_count(),
        1,
        "peers are looked at once a second, not every tick"
    );
    bridge.harness.step(Duration::from_secs(1)).unwrap();
    assert_eq!(bridge.harness.service.peer_count(), 2);

    ended.store(true, Ordering::Relaxed);
    let err = bridge.harness.step(TICK).unwrap_err();
    assert!(err.to_string().contains("inbound"), "{err}");
}
