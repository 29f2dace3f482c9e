//! On one host, who may talk to the blimp is who may open the lab's shared
//! memory. iceoryx2 0.10 fixes the permissions at build time (no config
//! key): every segment, static file and socket is created for its owner
//! only (0600 / 0400), unless the crate feature `dev_permissions` is on,
//! which opens everything to everyone. The workspace's iceoryx2 dependency
//! has default features off and never enables it; this test fails if
//! anything in the build does. The one exception iceoryx2 makes on purpose
//! is the domain's node counter (`…global_mgmt`), readable and writable by
//! all: it holds a count, no messages. So the lab runs every service as one
//! user (supervisord's `user=`, systemd's `User=`).

use crate::support;

use hint_bus::{Bus, BusConfig};
use hint_msgs::topics;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

fn mode(path: &Path) -> u32 {
    std::fs::symlink_metadata(path)
        .unwrap()
        .permissions()
        .mode()
        & 0o777
}

#[test]
fn the_labs_shared_memory_is_for_its_owner_only() {
    let domain = support::domain("perm");
    let mut checked = 0;
    {
        let config = hint_system_tests::repo_root().join("deploy/iceoryx2.toml");
        let mut bus_config = BusConfig::with_fixed_domain("test-perm", &domain);
        bus_config.iceoryx2_config = Some(config);
        let bus = Bus::open(&bus_config).unwrap();
        let hints = bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
        let sub = bus.subscriber(&topics::DIRECTIONAL_HINT).unwrap();
        hints.publish(support::hint("perm", 1)).unwrap();
        assert!(sub.receive().unwrap().is_some());
        let files = hint_bus::stale_files(&domain);
        assert!(
            files.iter().any(|f| f.starts_with("/dev/shm")),
            "no shared memory of the domain found: {files:?}"
        );
        for f in &files {
            let name = f.file_name().unwrap().to_string_lossy().to_string();
            let m = mode(f);
            if name.ends_with("global_mgmt") {
                // iceoryx2's node counter, shared with every user on purpose.
                continue;
            }
            assert_eq!(
                m & 0o077,
                0,
                "{} is {m:o}: open to group or others",
                f.display()
            );
            checked += 1;
        }
        eprintln!("{checked} files of the domain checked: owner only");
    }
    assert!(checked >= 4, "only {checked} files checked");
    assert!(support::sweep(&domain).is_empty());
}
