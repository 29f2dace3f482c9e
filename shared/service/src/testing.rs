//! For a service's tests: a private domain with a node named as the service
//! and one for the test's own ports (in-process tests), or a private domain
//! alone for the processes a test spawns.

use hint_bus::{Bus, BusConfig, Domain};
use std::sync::{Mutex, Once};

/// A private domain (`<name>-<pid>`), swept when dropped. The service
/// opens its ports on [`TestDomain::service`], a node of its own name, so
/// the graph's check applies to it; the test publishes its inputs and reads
/// the outputs on [`TestDomain::test`] (`test-world`, a node the graph does
/// not know). Keep it as the last field of the test's struct, after the
/// ports.
pub struct TestDomain {
    // Options so that drop can close both nodes before the sweep: a sweep
    // that sees a live node leaves the domain's management segment behind
    // (a file in /dev/shm per test run).
    service: Option<Bus>,
    test: Option<Bus>,
    domain: Domain,
}

impl TestDomain {
    pub fn new(service_node: &str, name: &str) -> Self {
        let domain = Domain::new(&format!("{name}-{}", std::process::id()))
            .expect("a test's domain name is valid");
        sweep_again_at_exit(&domain);
        Self {
            service: Some(Self::node(&domain, service_node)),
            test: Some(Self::node(&domain, "test-world")),
            domain,
        }
    }

    fn node(domain: &Domain, name: &str) -> Bus {
        Bus::open(&BusConfig::with_fixed_domain(name, domain)).expect("the test's bus opens")
    }

    /// The service's node.
    pub fn service(&self) -> &Bus {
        self.service.as_ref().expect("open until dropped")
    }

    /// The test's node, for its own ports.
    pub fn test(&self) -> &Bus {
        self.test.as_ref().expect("open until dropped")
    }

    /// Another node on the domain: a second process of a service (a
    /// standby beside the active one).
    pub fn another(&self, node: &str) -> Bus {
        Self::node(&self.domain, node)
    }

    pub fn domain(&self) -> &Domain {
        &self.domain
    }
}

impl Drop for TestDomain {
    fn drop(&mut self) {
        drop(self.service.take());
        drop(self.test.take());
        let _ = Bus::sweep(&self.domain);
    }
}

/// A private domain (`<prefix><pid>`) for the processes a test spawns
/// (`HINT_DOMAIN`), on which the test may open nodes of its own: swept when
/// dropped, and again when the test's process exits (a child still alive
/// at the first sweep keeps the domain's management segment).
pub struct ScratchDomain(Domain);

impl ScratchDomain {
    pub fn new(prefix: &str) -> Self {
        let domain = Domain::new(&format!("{prefix}{}", std::process::id()))
            .expect("a test's domain name is valid");
        sweep_again_at_exit(&domain);
        Self(domain)
    }

    pub fn domain(&self) -> &Domain {
        &self.0
    }

    /// For `HINT_DOMAIN` and `--domain`.
    pub fn name(&self) -> &str {
        self.0.name()
    }
}

impl Drop for ScratchDomain {
    fn drop(&mut self) {
        let _ = Bus::sweep(&self.0);
    }
}

/// The domains this process made, swept once more when it exits: a test
/// that drops its `TestDomain` before the harness holding the service's
/// ports (`let (h, world) = ...` drops `world` first) sweeps while the
/// service's node is still alive, which keeps the domain's management
/// segment (a file in /dev/shm per test run). By exit every node is gone.
static MADE: Mutex<Vec<Domain>> = Mutex::new(Vec::new());

fn sweep_again_at_exit(domain: &Domain) {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // SAFETY: atexit takes a plain function that lives for the process.
        unsafe { libc::atexit(sweep_made_domains) };
    });
    if let Ok(mut made) = MADE.lock() {
        if !made.contains(domain) {
            made.push(domain.clone());
        }
    }
}

extern "C" fn sweep_made_domains() {
    // A panic must not unwind out of an atexit handler.
    let _ = std::panic::catch_unwind(|| {
        if let Ok(made) = MADE.lock() {
            for d in made.iter() {
                let _ = Bus::sweep(d);
            }
        }
    });
}
