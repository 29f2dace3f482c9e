//! Purpose-built processes for hint-bus's multi-process tests: a receiver of
//! every topic, a late joiner, a subscriber that never reads, a publisher
//! that runs until killed. The domain comes from `HINT_DOMAIN`.
//! Prints `ready` on stdout once its ports exist, then one line per event.

use hint_bus::{testing, Bus, BusConfig, BusError, TopicSubscriber};
use hint_msgs::{topics, Message};
use iceoryx2::prelude::CallbackProgression;
use std::io::Write;
use std::time::{Duration, Instant};

const GIVE_UP: Duration = Duration::from_secs(20);

fn main() {
    let role = std::env::args().nth(1).unwrap_or_default();
    let code = match run(&role) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hint-bus-fixture {role}: {e}");
            2
        }
    };
    std::process::exit(code);
}

fn say(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

fn run(role: &str) -> Result<i32, BusError> {
    let bus = Bus::open(&BusConfig::new(&format!("fixture-{role}"), None))?;
    match role {
        "receive-all" => receive_all(&bus),
        "late-estimate" => late_estimate(&bus),
        "hang-subscriber" => {
            // Never reads; leaves on SIGTERM (and can only be SIGKILLed otherwise).
            let _setpoints = bus.subscriber(&topics::SETPOINT)?;
            say("ready");
            while !bus.stop_requested() {
                std::thread::sleep(Duration::from_millis(20));
            }
            Ok(0)
        }
        "wait-estimates" => {
            // Blocks in long waits: how fast does it notice SIGTERM?
            let estimates = bus.subscriber(&topics::ESTIMATE)?;
            say("ready");
            while !bus.stop_requested() {
                let events = estimates.wait(Duration::from_secs(10))?;
                say(&format!("woke {events:?}"));
            }
            Ok(0)
        }
        "publish-poses" => {
            let poses = bus.publisher(&topics::POSE)?;
            say("ready");
            while !bus.stop_requested() {
                poses.publish(testing::pose())?;
                std::thread::sleep(Duration::from_millis(5));
            }
            Ok(0)
        }
        other => {
            eprintln!("unknown role {other:?}");
            Ok(64)
        }
    }
}

/// Prints `<Kind> <Debug>` for the first message of every topic, then exits 0.
fn receive_all(bus: &Bus) -> Result<i32, BusError> {
    let pose = bus.subscriber(&topics::POSE)?;
    let inc = bus.subscriber(&topics::PUSH_INCREMENT)?;
    let state = bus.subscriber(&topics::PUSH_STATE)?;
    let hint = bus.subscriber(&topics::DIRECTIONAL_HINT)?;
    let transcript = bus.subscriber(&topics::TRANSCRIPT)?;
    let estimate = bus.subscriber(&topics::ESTIMATE)?;
    let setpoint = bus.subscriber(&topics::SETPOINT)?;
    let estop = bus.subscriber(&topics::ESTOP)?;
    let waitset = bus.waitset()?;
    let _guards = [
        pose.attach_to(&waitset)?,
        inc.attach_to(&waitset)?,
        state.attach_to(&waitset)?,
        hint.attach_to(&waitset)?,
        transcript.attach_to(&waitset)?,
        estimate.attach_to(&waitset)?,
        setpoint.attach_to(&waitset)?,
        estop.attach_to(&waitset)?,
    ];
    say("ready");
    let mut seen = [false; 8];
    let start = Instant::now();
    while !seen.iter().all(|&s| s) {
        if start.elapsed() > GIVE_UP {
            return Ok(3);
        }
        let mut failure = None;
        waitset
            .wait_and_process_once_with_timeout(
                |_| {
                    let r = (|| {
                        print_new(&pose, &mut seen[0])?;
                        print_new(&inc, &mut seen[1])?;
                        print_new(&state, &mut seen[2])?;
                        print_new(&hint, &mut seen[3])?;
                        print_new(&transcript, &mut seen[4])?;
                        print_new(&estimate, &mut seen[5])?;
                        print_new(&setpoint, &mut seen[6])?;
                        print_new(&estop, &mut seen[7])
                    })();
                    if let Err(e) = r {
                        failure = Some(e);
                        return CallbackProgression::Stop;
                    }
                    CallbackProgression::Continue
                },
                Duration::from_millis(500),
            )
            .map_err(|e| BusError::WaitSet {
                cause: format!("{e:?}"),
            })?;
        if let Some(e) = failure {
            return Err(e);
        }
    }
    Ok(0)
}

fn print_new<T: Message>(sub: &TopicSubscriber<T>, seen: &mut bool) -> Result<(), BusError> {
    sub.take_events()?;
    while let Some(msg) = sub.receive()? {
        if !*seen {
            say(&format!("{} {:?}", T::KIND, msg));
            *seen = true;
        }
    }
    Ok(())
}

/// Joins after the estimate was published; prints it if history delivers it.
fn late_estimate(bus: &Bus) -> Result<i32, BusError> {
    let estimates = bus.subscriber(&topics::ESTIMATE)?;
    say("ready");
    let start = Instant::now();
    while start.elapsed() < GIVE_UP {
        estimates.wait(Duration::from_millis(200))?;
        if let Some(e) = estimates.receive()? {
            say(&format!("Estimate {e:?}"));
            return Ok(0);
        }
    }
    Ok(3)
}
