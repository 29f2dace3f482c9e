//! The recorded session replayed over loopback to the running `hint-mocap`
//! (unicast): a fake Motive answers the handshake with the captured server
//! info and model definitions, then sends the 518 captured frames at their
//! recorded times. Every frame must come out on `hint/one/mocap/pose`, in
//! order, at the recorded rate, with the printout's pose and heading after
//! the Y-up conversion. The recording tracks one rigid body; for several,
//! its frames are replayed with a second body spliced in (RaceQuad's bytes
//! moved by a known offset, as body 7): each body's poses on its own
//! blimp's topic, none on another's.

use crate::support;

use hint_bus::{Bus, BusConfig, Domain, DOMAIN_ENV};
use hint_mocap::natnet::{id, split_header};
use hint_msgs::{topics, BlimpId, Pose};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::*;

/// Heading from a printed Y-up quaternion, converted by hand here:
/// (qx, qy, qz) Y-up → (qx, −qz, qy) z-up, then the z-y-x yaw.
fn printed_heading(v: &[f64; 7]) -> f64 {
    let (x, y, z, w) = (v[3], -v[5], v[4], v[6]);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

struct FakeMotive {
    socket: UdpSocket,
    keepalives: usize,
    disconnects: usize,
}

impl FakeMotive {
    /// Answers until the client has its model definitions; returns the client's address.
    fn handshake(&mut self, server_info: &[u8], model_def: &[u8]) -> std::net::SocketAddr {
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut buf = [0u8; 2048];
        let mut got_info = false;
        loop {
            assert!(
                Instant::now() < deadline,
                "hint-mocap never completed the handshake"
            );
            let Ok((n, from)) = self.socket.recv_from(&mut buf) else {
                continue;
            };
            match split_header(&buf[..n]).map(|h| h.0) {
                Ok(id::CONNECT) => {
                    self.socket.send_to(server_info, from).unwrap();
                    got_info = true;
                }
                Ok(id::REQUEST_MODELDEF) if got_info => {
                    self.socket.send_to(model_def, from).unwrap();
                    return from;
                }
                Ok(id::KEEPALIVE) => self.keepalives += 1,
                other => panic!("unexpected request {other:?}"),
            }
        }
    }

    fn drain(&mut self) {
        let mut buf = [0u8; 2048];
        while let Ok((n, _)) = self.socket.recv_from(&mut buf) {
            match split_header(&buf[..n]).map(|h| h.0) {
                Ok(id::KEEPALIVE) => self.keepalives += 1,
                Ok(id::DISCONNECT) => self.disconnects += 1,
                _ => {}
            }
        }
    }
}

/// The replayed session: what came out on each blimp's pose topic.
struct Replayed {
    /// Per blimp asked for, in order: every pose received.
    poses: Vec<Vec<Pose>>,
    status: std::process::ExitStatus,
    keepalives: usize,
    disconnects: usize,
    /// Capture seconds of each frame sent, first to last.
    recorded_s: f64,
}

/// Runs `hint-mocap` with `bodies` (TOML) and `args`, answers its handshake,
/// sends the captured frames (each through `edit`, by index) at their
/// recorded times, and collects the poses of `blimps` until it stops.
fn replay(
    bodies: &str,
    args: &[&str],
    blimps: &[&str],
    edit: impl Fn(usize, &[u8]) -> Vec<u8>,
) -> Replayed {
    let packets = capture();
    let from_server = |c: &&Captured| c.src.0 == [192, 168, 0, 106];
    let kind = |c: &Captured| split_header(&c.payload).unwrap().0;
    // The connect reply (the other server info answers the discovery broadcast).
    let server_info = packets
        .iter()
        .filter(from_server)
        .find(|c| kind(c) == id::SERVERINFO && c.dst.1 == 49467)
        .unwrap();
    let model_def = packets.iter().find(|c| kind(c) == id::MODELDEF).unwrap();
    let frames: Vec<&Captured> = packets
        .iter()
        .filter(|c| kind(c) == id::FRAMEOFDATA)
        .collect();
    assert_eq!(frames.len(), 518);

    let tag = blimps.join("_");
    let domain = Domain::new(&format!("t{}_mocap_replay_{tag}", std::process::id())).unwrap();
    let bus = Bus::open(&BusConfig::with_fixed_domain("replay-check", &domain)).unwrap();
    let subs: Vec<_> = blimps
        .iter()
        .map(|b| {
            bus.subscriber_for(&topics::POSE, &BlimpId::new(b).unwrap())
                .unwrap()
        })
        .collect();

    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let port = socket.local_addr().unwrap().port();
    let mut motive = FakeMotive {
        socket,
        keepalives: 0,
        disconnects: 0,
    };
    let config = std::env::temp_dir().join(format!(
        "hint-mocap-replay-{}-{tag}.toml",
        std::process::id()
    ));
    std::fs::write(
        &config,
        format!(
            "server_address = \"127.0.0.1\"\nlocal_address = \"127.0.0.1\"\ncommand_port = {port}\n\
             data_port = 0\nmode = \"unicast\"\nup_axis = \"y\"\n\
             keepalive_ms = 250\nrate_band_hz = [110.0, 130.0]\n{bodies}\n"
        ),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hint-mocap"))
        .arg("--config")
        .arg(&config)
        .args(args)
        .env(DOMAIN_ENV, domain.name())
        .env_remove(hint_msgs::BLIMP_ENV)
        .stdin(Stdio::null())
        .spawn()
        .expect("starting hint-mocap");

    let client = motive.handshake(&server_info.payload, &model_def.payload);
    std::thread::sleep(Duration::from_millis(300));
    // Send each frame at its recorded time after the first.
    motive.socket.set_nonblocking(true).unwrap();
    let start = Instant::now();
    let t0 = frames[0].t;
    let mut received: Vec<Vec<Pose>> = vec![Vec::new(); blimps.len()];
    let take = |received: &mut Vec<Vec<Pose>>| {
        for (sub, out) in subs.iter().zip(received.iter_mut()) {
            while let Some(p) = sub.receive().unwrap() {
                out.push(p);
            }
        }
    };
    for (k, f) in frames.iter().enumerate() {
        let due = start + Duration::from_secs_f64(f.t - t0);
        while Instant::now() < due {
            std::thread::sleep(Duration::from_micros(200));
        }
        motive.socket.send_to(&edit(k, &f.payload), client).unwrap();
        motive.drain();
        take(&mut received);
    }
    // Until the first blimp has every frame (or 5 s pass).
    let deadline = Instant::now() + Duration::from_secs(5);
    while received[0].iter().filter(|p| p.mocap_frame_id != 0).count() < 518
        && Instant::now() < deadline
    {
        let _ = subs[0].wait(Duration::from_millis(20));
        take(&mut received);
    }
    // After the stream ends, the service says the bodies are lost (no frame id).
    std::thread::sleep(Duration::from_millis(200));
    take(&mut received);
    // SAFETY: plain kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    motive.drain();
    let _ = std::fs::remove_file(&config);
    // Leave nothing of this test's domain in shared memory.
    drop(subs);
    drop(bus);
    Bus::sweep(&domain).unwrap();
    Replayed {
        poses: received,
        status,
        keepalives: motive.keepalives,
        disconnects: motive.disconnects,
        recorded_s: frames[517].t - frames[0].t,
    }
}

/// The poses of frames (not of silence) match the printout's RaceQuad
/// moved by `offset` (z-up), converted to z-up by hand, and stand still.
fn check_against_printout(framed: &[&Pose], offset: [f64; 3]) {
    let printed = printout();
    let last_printed = printed.values().last().unwrap().rigid_bodies[0].3;
    for p in framed {
        let (v, tolerance) = match printed.get(&(p.mocap_frame_id as i64)) {
            Some(f) => (f.rigid_bodies[0].3, 0.005 + 1e-6),
            // Past the printout's 251 frames: the body stays where it was.
            None => (last_printed, 0.01),
        };
        let expected = [v[0] + offset[0], -v[2] + offset[1], v[1] + offset[2]];
        for k in 0..3 {
            assert!(
                (p.position[k] - expected[k]).abs() <= tolerance,
                "{:?} vs {expected:?}",
                p.position
            );
        }
        // The printed quaternion's 2 decimals move the heading by < 0.03 rad.
        assert!(
            (p.heading - printed_heading(&v)).abs() < 0.03,
            "{} vs {}",
            p.heading,
            printed_heading(&v)
        );
        assert!(
            p.velocity.iter().all(|v| v.abs() < 0.05),
            "a static body: {:?}",
            p.velocity
        );
    }
}

fn framed(poses: &[Pose]) -> Vec<&Pose> {
    poses.iter().filter(|p| p.mocap_frame_id != 0).collect()
}

#[test]
fn the_captured_session_comes_out_whole_in_order_at_its_rate_with_the_printed_pose() {
    let r = replay("rigid_body = \"RaceQuad\"", &[], &["one"], |_, p| {
        p.to_vec()
    });
    let received = &r.poses[0];
    let framed = framed(received);
    let ids: Vec<u64> = framed.iter().map(|p| p.mocap_frame_id).collect();
    assert_eq!(
        ids,
        (162_734..=163_251).collect::<Vec<u64>>(),
        "every frame, in order, once"
    );
    assert!(framed
        .iter()
        .all(|p| p.is_tracked() && p.rigid_body_id == 2));
    let tail = received.last().unwrap();
    assert!(
        !tail.is_tracked() && tail.mocap_frame_id == 0,
        "silence is published as lost: {tail:?}"
    );

    // Pose and heading: the printout's values, converted to z-up by hand.
    check_against_printout(&framed, [0.0; 3]);
    assert!(
        (framed[0].heading - -1.07).abs() < 0.01,
        "{}",
        framed[0].heading
    );

    // Motive's latency figure for the first frame: "System latency : 5.50 milliseconds".
    assert!(prints_as(
        framed[0].mocap_latency_ns as f64 / 1e6,
        printout()[&162_734].system_latency_ms
    ));

    // Rate: Motive's exposure clock at 120 Hz, and arrivals at the recorded pace.
    for w in framed.windows(2) {
        let dt = (w[1].mocap_exposure_ns - w[0].mocap_exposure_ns) as f64 / 1e6;
        assert!((dt - 1000.0 / 120.0).abs() < 0.5, "exposure step {dt} ms");
    }
    let span_ms = (framed[517].mocap_exposure_ns - framed[0].mocap_exposure_ns) as f64 / 1e6;
    assert!(
        (span_ms / 517.0 - 1000.0 / 120.0).abs() < 0.01,
        "mean exposure step {} ms",
        span_ms / 517.0
    );
    let recorded = r.recorded_s;
    let observed =
        (framed[517].header.source_stamp_ns - framed[0].header.source_stamp_ns) as f64 / 1e9;
    assert!(
        (observed - recorded).abs() < 0.05 * recorded,
        "{observed} s vs recorded {recorded} s"
    );
    let hz = 517.0 / observed;
    assert!((hz - 120.0).abs() < 6.0, "{hz} Hz");

    assert!(r.keepalives >= 3, "unicast keep-alives: {}", r.keepalives);
    assert_eq!(r.status.code(), Some(0), "clean stop on SIGTERM");
    assert_eq!(r.disconnects, 1, "says goodbye");
}

/// Body two (id 7) sits this far from RaceQuad, in Motive's Y-up axes...
const OFFSET_Y_UP: [f32; 3] = [1.0, 0.25, -0.5];
/// ...which is this in our z-up world: (x, y, z) → (x, −z, y).
const OFFSET_Z_UP: [f64; 3] = [1.0, 0.5, 0.25];
/// Frames (by index) from which body two is taken out: 0.5 s at 120 Hz.
const TWO_AWAY: std::ops::Range<usize> = 200..260;

#[test]
fn two_bodies_of_one_stream_come_out_each_on_its_own_blimps_topic() {
    let bodies = "[[body]]\nblimp = \"one\"\nrigid_body = \"RaceQuad\"\n\
                  [[body]]\nblimp = \"two\"\nrigid_body_id = 7\n";
    // --blimp names no body's blimp here: the tables name their own.
    let r = replay(
        bodies,
        &["--blimp", "three"],
        &["one", "two", "three"],
        |k, p| {
            with_rigid_bodies(p, |rbs| {
                assert_eq!(rbs.len(), 1, "the recording has one rigid body");
                if !TWO_AWAY.contains(&k) {
                    let two = moved_copy(&rbs[0], 7, OFFSET_Y_UP);
                    rbs.push(two);
                }
            })
        },
    );
    assert_eq!(r.status.code(), Some(0), "clean stop on SIGTERM");
    let (one, two, three) = (&r.poses[0], &r.poses[1], &r.poses[2]);
    assert!(
        three.is_empty(),
        "no body is blimp three's: {} poses",
        three.len()
    );
    assert!(
        one.iter().all(|p| p.rigid_body_id == 2),
        "only RaceQuad on one"
    );
    assert!(
        two.iter().all(|p| p.rigid_body_id == 7),
        "only body 7 on two"
    );

    // One: every frame, tracked, at the printout's place, never lost.
    let one_framed = framed(one);
    let ids: Vec<u64> = one_framed.iter().map(|p| p.mocap_frame_id).collect();
    assert_eq!(ids, (162_734..=163_251).collect::<Vec<u64>>());
    assert!(one_framed.iter().all(|p| p.is_tracked()));
    let one_lost_early = one.iter().take_while(|p| p.mocap_frame_id != 0).count();
    assert_eq!(one_lost_early, 518, "one goes on while two is away");
    check_against_printout(&one_framed, [0.0; 3]);

    // Two: every frame it was in, at the printout's place moved by the offset.
    let two_framed = framed(two);
    let expected: Vec<u64> = (0..518usize)
        .filter(|k| !TWO_AWAY.contains(k))
        .map(|k| 162_734 + k as u64)
        .collect();
    let ids: Vec<u64> = two_framed.iter().map(|p| p.mocap_frame_id).collect();
    assert_eq!(ids, expected, "two: the frames it was in, in order, once");
    assert!(two_framed.iter().all(|p| p.is_tracked()));
    check_against_printout(&two_framed, OFFSET_Z_UP);
    // While away (0.5 s), lost poses every stale_after_ms (50 ms): about 9,
    // the first 50 ms after its last frame.
    let away_at = two
        .iter()
        .position(|p| p.mocap_frame_id == 162_734 + TWO_AWAY.start as u64 - 1)
        .unwrap();
    let lost_while_away = two[away_at + 1..]
        .iter()
        .take_while(|p| p.mocap_frame_id == 0)
        .collect::<Vec<_>>();
    assert!(
        (7..=10).contains(&lost_while_away.len()),
        "{} lost poses while away",
        lost_while_away.len()
    );
    assert!(lost_while_away.iter().all(|p| !p.is_tracked()));
    let first_gap_ms = (lost_while_away[0].header.source_stamp_ns
        - two[away_at].header.source_stamp_ns) as f64
        / 1e6;
    assert!(
        (50.0..70.0).contains(&first_gap_ms),
        "lost {first_gap_ms} ms after its last frame"
    );
    let tail = two.last().unwrap();
    assert!(!tail.is_tracked() && tail.mocap_frame_id == 0);
}
