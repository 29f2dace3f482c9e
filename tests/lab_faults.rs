//! Faults the live lab must survive, each with the real binaries under
//! supervisord (deploy/supervisord/sim-lab.conf): a service SIGKILLed mid
//! trial, an upstream down, bad input on a topic.

use hint_bus::testing;
use hint_msgs::{monotonic_ns, topics, EvidenceKind, Pose, PushPhase, SetpointMode};
use hint_system_tests::lab::{from_successor, wait_until, Lab, LabOptions, Seen, SERVICES};
use std::time::Duration;

const TRIAL_TIMEOUT: Duration = Duration::from_secs(150);
/// deploy/lab/radio.toml: the watchdog's bounds and the radio's tick.
const POSE_TIMEOUT_MS: u64 = 100;
const ESTIMATE_TIMEOUT_MS: u64 = 500;
const TICK_MS: u64 = 20;
/// Scheduling slack on a loaded 2-core machine, on top of bound + tick.
const SLACK_MS: u64 = 150;

fn speed(s: &Seen<hint_msgs::Setpoint>) -> f64 {
    s.msg.velocity[0].hypot(s.msg.velocity[1])
}

fn streaming_towards_a_goal(lab: &Lab) -> bool {
    lab.probe().with(|r| {
        r.setpoints.last().is_some_and(|s| {
            s.msg.mode() == Ok(SetpointMode::Streaming)
                && speed(s) > 0.05
                && monotonic_ns() - s.at_ns < 100_000_000
        })
    })
}

/// The pids of every service but `killed`.
fn others(lab: &Lab, killed: &str) -> Vec<(&'static str, Option<i32>)> {
    SERVICES
        .iter()
        .filter(|s| **s != killed)
        .map(|s| (*s, lab.pid(s)))
        .collect()
}

/// How often supervisord has started `program` in this lab.
fn spawns(lab: &Lab, program: &str) -> usize {
    lab.log("supervisord")
        .matches(&format!("spawned: '{program}'"))
        .count()
}

fn assert_trial_reached(lab: &Lab, target: &str) {
    let trials = lab.wait_trials(TRIAL_TIMEOUT);
    assert_eq!(trials[0]["target"], target, "{trials}");
    assert_eq!(trials[0]["committed"], target, "{trials}");
    assert_eq!(trials[0]["reached"], true, "{trials}");
}

/// kill -9 of `program` at the moment `when` holds: supervisord restarts it,
/// nothing else restarts, the successor publishes again (it was not blocked
/// by its predecessor's shared memory), and the trial still ends at the
/// target. Returns the lab and the kill time for further checks.
fn kill_mid_trial(
    name: &str,
    program: &str,
    target: &'static str,
    when: impl Fn(&Lab) -> bool,
    republished: impl Fn(&Lab, u64) -> bool,
) -> (Lab, u64) {
    let lab = Lab::start(
        name,
        LabOptions {
            targets: Some(vec![target]),
            seed: 2,
            ..Default::default()
        },
    );
    assert!(
        wait_until(Duration::from_secs(60), || when(&lab)),
        "the trial never reached the moment to kill {program}"
    );
    let before = others(&lab, program);
    let killed_at = monotonic_ns();
    let old = lab.kill9(program);
    let new = lab.wait_restarted(program, old, Duration::from_secs(10));
    assert!(
        wait_until(Duration::from_secs(10), || republished(&lab, killed_at)),
        "{program} (pid {new}) was restarted but publishes nothing"
    );
    assert_eq!(others(&lab, program), before, "something else restarted");
    assert_trial_reached(&lab, target);
    assert_eq!(
        others(&lab, program),
        before,
        "something else restarted later in the trial"
    );
    for p in SERVICES.iter().chain(["participant"].iter()) {
        let expected = if *p == program { 2 } else { 1 };
        assert_eq!(
            spawns(&lab, p),
            expected,
            "supervisord started {p} {} times",
            spawns(&lab, p)
        );
    }
    assert_eq!(lab.pid(program), Some(new), "{program} restarted twice");
    (lab, killed_at)
}

#[test]
fn a_push_detector_killed_mid_push_is_restarted_and_the_trial_ends_at_the_target() {
    let (lab, _) = kill_mid_trial(
        "kill-push",
        "push",
        "shelf",
        |lab| {
            lab.probe().with(|r| {
                r.push_states
                    .last()
                    .is_some_and(|s| s.msg.phase() == Ok(PushPhase::InPush))
            })
        },
        |lab, killed_at| {
            // The successor's state, from a publisher id not seen before the kill.
            lab.probe()
                .with(|r| from_successor(&r.push_states, killed_at).next().is_some())
        },
    );
    lab.finish();
}

#[test]
fn a_filter_killed_mid_trial_restores_the_posterior_it_had() {
    let (lab, killed_at) = kill_mid_trial(
        "kill-filter",
        "filter",
        "door",
        // After the push committed: the posterior is no longer the prior.
        |lab| {
            lab.probe()
                .with(|r| r.estimates.last().is_some_and(|e| e.msg.commitments >= 1))
        },
        |lab, killed_at| {
            lab.probe().with(|r| {
                let last_old = r.estimates.iter().rev().find(|e| e.at_ns < killed_at);
                r.estimates.iter().any(|e| {
                    e.at_ns > killed_at
                        && Some(e.msg.header.publisher_id)
                            != last_old.map(|o| o.msg.header.publisher_id)
                })
            })
        },
    );
    lab.probe().with(|r| {
        let old_id = r
            .estimates
            .iter()
            .rev()
            .find(|e| e.at_ns < killed_at)
            .expect("estimates before the kill")
            .msg
            .header
            .publisher_id;
        let before: Vec<_> = r
            .estimates
            .iter()
            .filter(|e| e.msg.header.publisher_id == old_id)
            .collect();
        // The successor's first estimate carries the restored belief.
        let restored = r
            .estimates
            .iter()
            .find(|e| e.at_ns > killed_at && e.msg.header.publisher_id != old_id)
            .expect("an estimate from the restarted filter");
        assert_eq!(restored.msg.evidence_kind(), Ok(EvidenceKind::None));
        let last_step = before.last().unwrap().msg.step;
        // A kill -9 loses at most the step in flight (published, not yet checkpointed).
        assert!(
            restored.msg.step == last_step || restored.msg.step + 1 == last_step,
            "restored step {} but the filter had reached step {last_step}",
            restored.msg.step
        );
        let same_step = before
            .iter()
            .rev()
            .find(|e| e.msg.step == restored.msg.step)
            .expect("the restored step was published before the kill");
        assert_eq!(
            restored.msg.posterior(),
            same_step.msg.posterior(),
            "posterior after the restart differs from the one before the kill"
        );
        assert_eq!(restored.msg.committed.goal, same_step.msg.committed.goal);
        assert_eq!(restored.msg.commitments, same_step.msg.commitments);
        assert_eq!(restored.msg.varsigma, same_step.msg.varsigma);
    });
    let log = lab.log("filter");
    assert!(
        log.contains("restored the belief from the checkpoint"),
        "the restarted filter did not say it restored its checkpoint:\n{log}"
    );
    lab.finish();
}

#[test]
fn a_radio_killed_while_streaming_is_restarted_and_the_trial_ends_at_the_target() {
    let (lab, killed_at) = kill_mid_trial(
        "kill-radio",
        "radio",
        "window",
        streaming_towards_a_goal,
        |lab, killed_at| {
            lab.probe().with(|r| {
                from_successor(&r.setpoints, killed_at)
                    .any(|s| s.msg.mode() == Ok(SetpointMode::Streaming))
            })
        },
    );
    // The successor steered by the last estimate at once (history), not by a new one.
    lab.probe().with(|r| {
        let first_new = r
            .setpoints
            .iter()
            .find(|s| s.at_ns > killed_at && s.msg.mode() == Ok(SetpointMode::Streaming))
            .expect("streaming after the restart");
        assert!(speed(first_new) > 0.0 || first_new.msg.estimate_seq > 0);
    });
    lab.finish();
}

/// The first setpoint after `since` that commands zero velocity in mode Watchdog.
fn first_watchdog_after(lab: &Lab, since: u64) -> Option<Seen<hint_msgs::Setpoint>> {
    lab.probe().with(|r| {
        r.setpoints
            .iter()
            .find(|s| s.msg.header.stamp_ns > since && s.msg.mode() == Ok(SetpointMode::Watchdog))
            .copied()
    })
}

#[test]
fn setpoints_go_to_zero_while_the_filter_or_the_pose_source_is_down_and_resume_after() {
    let lab = Lab::start(
        "watchdog",
        LabOptions {
            targets: Some(vec!["desk", "door"]),
            seed: 3,
            ..Default::default()
        },
    );
    for (program, bound_ms) in [("filter", ESTIMATE_TIMEOUT_MS), ("sim", POSE_TIMEOUT_MS)] {
        assert!(
            wait_until(Duration::from_secs(60), || streaming_towards_a_goal(&lab)),
            "the radio never streamed a velocity before stopping {program}"
        );
        let (ok, out) = lab.ctl(&["stop", program]);
        assert!(ok, "supervisorctl stop {program}: {out}");
        // The last input the radio had from it.
        let last_input_ns = lab.probe().with(|r| match program {
            "filter" => r.estimates.last().map(|e| e.msg.header.stamp_ns),
            _ => r.poses.last().map(|p| p.msg.header.stamp_ns),
        });
        let last_input_ns = last_input_ns.expect("inputs were seen");
        let bound_ns = (bound_ms + TICK_MS + SLACK_MS) * 1_000_000;
        assert!(
            wait_until(Duration::from_secs(3), || first_watchdog_after(
                &lab,
                last_input_ns
            )
            .is_some()),
            "no Watchdog setpoint after {program} stopped"
        );
        let wd = first_watchdog_after(&lab, last_input_ns).unwrap();
        let after_ms = (wd.msg.header.stamp_ns - last_input_ns) as f64 / 1e6;
        eprintln!("{program} down: Watchdog {after_ms:.0} ms after its last message");
        assert!(
            wd.msg.header.stamp_ns - last_input_ns <= bound_ns,
            "Watchdog only {after_ms:.0} ms after {program}'s last message (bound {bound_ms} ms)"
        );
        // While it stays down, every setpoint is zero.
        std::thread::sleep(Duration::from_millis(600));
        lab.probe().with(|r| {
            let down: Vec<_> = r
                .setpoints
                .iter()
                .filter(|s| s.msg.header.stamp_ns >= wd.msg.header.stamp_ns)
                .collect();
            assert!(
                down.len() >= 20,
                "the radio stopped publishing: {}",
                down.len()
            );
            for s in down {
                assert_eq!(s.msg.mode(), Ok(SetpointMode::Watchdog), "{s:?}");
                assert_eq!(speed(s), 0.0, "{s:?}");
            }
        });
        let restarted_at = monotonic_ns();
        let (ok, out) = lab.ctl(&["start", program]);
        assert!(ok, "supervisorctl start {program}: {out}");
        assert!(
            wait_until(Duration::from_secs(10), || lab.probe().with(|r| r
                .setpoints
                .iter()
                .any(
                    |s| s.at_ns > restarted_at && s.msg.mode() == Ok(SetpointMode::Streaming)
                ))),
            "streaming did not resume after {program} came back"
        );
        assert!(
            lab.log("radio")
                .contains("watchdog: commanding zero velocity"),
            "the radio did not log the watchdog"
        );
    }
    lab.finish();
}

#[test]
fn a_nan_pose_and_an_out_of_range_estimate_are_dropped_with_a_log_line_and_never_acted_on() {
    // No participant: nothing is committed, so the radio holds at zero, and
    // anything it did with the injected estimate would show as a velocity.
    let lab = Lab::start(
        "bad-input",
        LabOptions {
            targets: None,
            seed: 4,
            ..Default::default()
        },
    );
    let pids = lab.service_pids();
    let injected_from = monotonic_ns();
    {
        let bus = lab.bus("test-injector");
        let poses = bus.publisher(&topics::POSE).unwrap();
        let estimates = bus.publisher(&topics::ESTIMATE).unwrap();
        // Desk (goal 2 at [-2.5, 0]), committed: acted on, the blimp would
        // fly towards −x at once.
        let mut bad = testing::estimate();
        bad.committed =
            hint_msgs::Intent::new(2, [-2.5, 0.0], [-1.0, 0.0, 0.0, -1.0], 0.1, 1.6, 0.5);
        bad.commitments = 3;
        bad.posterior[0] = 7.0; // out of [0, 1]
        for _ in 0..60 {
            poses
                .publish_unchecked(Pose::tracked([f64::NAN, 0.0, 1.0], [0.0; 3], 0.0))
                .unwrap();
            estimates.publish_unchecked(bad).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        // Let the radio tick on what it has for a while.
        std::thread::sleep(Duration::from_millis(300));
    }
    lab.probe().with(|r| {
        let after: Vec<_> = r
            .setpoints
            .iter()
            .filter(|s| s.at_ns > injected_from)
            .collect();
        assert!(after.len() >= 25, "too few setpoints: {}", after.len());
        for s in &after {
            assert!(s.msg.velocity.iter().all(|v| v.is_finite()), "{s:?}");
            assert_eq!(speed(s), 0.0, "the radio acted on bad input: {s:?}");
        }
    });
    assert_eq!(lab.service_pids(), pids, "a service fell over on bad input");
    // Control: the same estimate made valid is acted on (so the check above
    // would have seen it), even against the filter's own 10 Hz heartbeat.
    let control_from = monotonic_ns();
    {
        let bus = lab.bus("test-injector-valid");
        let estimates = bus.publisher(&topics::ESTIMATE).unwrap();
        let mut good = testing::estimate();
        good.committed =
            hint_msgs::Intent::new(2, [-2.5, 0.0], [-1.0, 0.0, 0.0, -1.0], 0.1, 1.6, 0.5);
        good.commitments = 3;
        for _ in 0..100 {
            estimates.publish(good).unwrap();
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    lab.probe().with(|r| {
        assert!(
            r.setpoints.iter().any(|s| s.at_ns > control_from
                && s.msg.mode() == Ok(SetpointMode::Streaming)
                && s.msg.velocity[0] < -0.1),
            "the radio did not act even on a valid injected estimate: the check proves nothing"
        );
    });
    // Logs name the service, with the blimp.
    for (program, topic) in [
        ("radio", "hint/one/mocap/pose"),
        ("radio", "hint/one/filter/estimate"),
        ("push", "hint/one/mocap/pose"),
    ] {
        let log = lab.log(program);
        assert!(
            log.lines()
                .any(|l| l.contains("dropped an invalid message") && l.contains(topic)),
            "{program} did not log dropping the bad {topic}:\n{log}"
        );
    }
    lab.finish();
}
