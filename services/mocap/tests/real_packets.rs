//! Every real packet decodes, with the values the NatNet SDK's own
//! SampleClient printed for the same session (raw/SampleClient_output.txt);
//! packets from other sessions are checked against python_natnet's
//! published expectations (its tests, "verified against SampleClient").

use crate::support;

use hint_mocap::natnet::frame::FrameOfData;
use hint_mocap::natnet::{decode, id, split_header, DataDescription, Message, Version};
use support::*;

const V3: Version = Version::new(3, 0);
const V2_10: Version = Version::new(2, 10);

fn version_of(name: &str) -> Version {
    if name.contains("_v2") {
        V2_10
    } else {
        V3
    }
}

fn frame(name: &str) -> FrameOfData {
    match decode(&packet(name), version_of(name)).unwrap() {
        Message::FrameOfData(f) => *f,
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn every_packet_file_decodes_to_the_message_its_name_says() {
    let files = packet_files();
    assert_eq!(files.len(), 16, "{files:?}");
    for name in files {
        let m = decode(&packet(&name), version_of(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expected = match name.split('_').next().unwrap() {
            "connect" => "connect",
            "discovery" => "discovery",
            "echorequest" => "echo request",
            "echoresponse" => "echo response",
            "mocapframe" => "frame of data",
            "modeldef" => "model definitions",
            "requestmodeldef" => "model definitions request",
            "serverinfo" => "server info",
            other => panic!("unexpected file {other}"),
        };
        assert_eq!(m.kind(), expected, "{name}");
        if let Message::FrameOfData(f) = m {
            assert_eq!(
                (f.end_of_data, f.trailing_bytes),
                (Some(0), 0),
                "{name} fully consumed"
            );
        }
    }
}

#[test]
fn server_info_matches_the_printout() {
    // "Application: Motive (ver. 2.1.0.0)", "NatNet Version: 3.0.0.0".
    let Message::ServerInfo(info) = decode(&packet("serverinfo_packet_v3.bin"), V3).unwrap() else {
        panic!()
    };
    assert_eq!(info.sender.application, "Motive");
    assert_eq!(info.sender.application_version.to_string(), "2.1.0.0");
    assert_eq!(info.sender.natnet_version.to_string(), "3.0.0.0");
    // python_natnet: clock 3312787 Hz, data port 1511, multicast to 239.255.42.99.
    assert_eq!(info.high_res_clock_frequency, Some(3_312_787));
    let c = info.connection.unwrap();
    assert_eq!(
        (c.data_port, c.multicast, c.multicast_group),
        (1511, true, [239, 255, 42, 99])
    );

    let Message::ServerInfo(v2) = decode(&packet("serverinfo_packet_v2.bin"), V2_10).unwrap()
    else {
        panic!()
    };
    assert_eq!(v2.sender.application, "Motive");
    assert_eq!(v2.sender.natnet_version, Version::new(2, 10));
    assert_eq!(v2.connection, None);
}

#[test]
fn model_definitions_match_the_printout() {
    let Message::ModelDef(m) = decode(&packet("modeldef_packet_v3.bin"), V3).unwrap() else {
        panic!()
    };
    // "Received 3 Data Descriptions"
    assert_eq!(m.descriptions.len(), 3);
    let DataDescription::RigidBody(rb) = &m.descriptions[0] else {
        panic!("{:?}", m.descriptions[0])
    };
    // "RigidBody Name : RaceQuad", "ID : 2", "Parent ID : -1", "Parent Offset : 0.00,0.00,0.00"
    assert_eq!(
        (rb.name.as_str(), rb.id, rb.parent_id, rb.offset),
        ("RaceQuad", 2, -1, [0.0; 3])
    );
    let printed = [
        [0.16, 0.04, -0.03],
        [-0.03, 0.04, -0.02],
        [0.19, -0.03, 0.15],
        [-0.07, 0.00, 0.03],
        [-0.06, -0.03, -0.14],
    ];
    assert_eq!(rb.markers.len(), 5);
    for (m, p) in rb.markers.iter().zip(printed) {
        for k in 0..3 {
            assert!(
                prints_as(f64::from(m.offset[k]), p[k]),
                "{:?} vs {p:?}",
                m.offset
            );
        }
    }
    let sets: Vec<_> = m.descriptions[1..]
        .iter()
        .map(|d| match d {
            DataDescription::MarkerSet { name, marker_names } => {
                (name.clone(), marker_names.clone())
            }
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(sets[0].0, "RaceQuad");
    assert_eq!(
        sets[0].1,
        ["Marker1", "Marker2", "Marker3", "Marker4", "Marker5"]
    );
    assert_eq!(sets[1].0, "all");
    assert_eq!(
        sets[1].1,
        [
            "RaceQuad_1",
            "RaceQuad_2",
            "RaceQuad_3",
            "RaceQuad_4",
            "RaceQuad_5"
        ]
    );
    assert_eq!(m.rigid_body_id("RaceQuad"), Some(2));
    assert_eq!(m.rigid_body_id("racequad"), None);
}

#[test]
fn skeleton_camera_and_natnet_2_model_definitions_decode() {
    // python_natnet's expectations for these (no printout covers them).
    let Message::ModelDef(m) = decode(&packet("modeldef_packet_skeleton_v3.bin"), V3).unwrap()
    else {
        panic!()
    };
    assert_eq!(m.descriptions.len(), 3);
    let DataDescription::Skeleton {
        name,
        id,
        rigid_bodies,
    } = &m.descriptions[0]
    else {
        panic!()
    };
    assert_eq!(
        (name.as_str(), *id, rigid_bodies.len()),
        ("Skeleton 002", 3, 21)
    );
    assert_eq!(rigid_bodies[0].name, "Skeleton 002_Hip");
    assert_eq!(rigid_bodies[20].name, "Skeleton 002_RToe");

    let Message::ModelDef(m) = decode(&packet("modeldef_packet_v2.bin"), V2_10).unwrap() else {
        panic!()
    };
    assert_eq!(m.descriptions.len(), 5);
    assert_eq!(m.rigid_body_id("RigidBody 1"), Some(1));
    let DataDescription::Skeleton {
        name,
        id,
        rigid_bodies,
    } = &m.descriptions[2]
    else {
        panic!()
    };
    assert_eq!((name.as_str(), *id, rigid_bodies.len()), ("Karlie", 4, 21));
    let DataDescription::MarkerSet { marker_names, .. } = &m.descriptions[4] else {
        panic!()
    };
    assert_eq!(marker_names.len(), 40);

    // Camera descriptions (type 5): the whole packet is consumed exactly.
    let Message::ModelDef(m) = decode(&packet("modeldef_packet_v3_2.bin"), V3).unwrap() else {
        panic!()
    };
    assert_eq!(m.descriptions.len(), 7);
    assert_eq!(m.rigid_body_id("crossbow"), Some(54));
    assert!(m
        .descriptions
        .iter()
        .any(|d| matches!(d, DataDescription::Camera { .. })));
}

/// One decoded frame against the printout's block for the same frame id.
fn check_against_printout(f: &FrameOfData, p: &PrintedFrame, clock_hz: f64) {
    assert_eq!(i64::from(f.frame_number), p.frame_id);
    assert!(
        prints_as(f.timestamp, p.timestamp),
        "timestamp {} vs {}",
        f.timestamp,
        p.timestamp
    );
    let cam = f.camera.unwrap();
    let ms = |ticks: u64| ticks as f64 / clock_hz * 1000.0;
    assert!(
        prints_as(ms(cam.software_latency_ticks()), p.software_latency_ms),
        "frame {}",
        p.frame_id
    );
    assert!(
        prints_as(ms(cam.system_latency_ticks()), p.system_latency_ms),
        "frame {}",
        p.frame_id
    );
    assert_eq!(f.other_markers.len(), p.other_markers.len());
    for (d, e) in f.other_markers.iter().zip(&p.other_markers) {
        assert!(
            (0..3).all(|k| prints_as(f64::from(d[k]), e[k])),
            "{d:?} vs {e:?}"
        );
    }
    assert_eq!(f.rigid_bodies.len(), p.rigid_bodies.len());
    for (rb, (id, err, valid, v)) in f.rigid_bodies.iter().zip(&p.rigid_bodies) {
        assert_eq!((rb.id, rb.tracking_valid()), (*id, *valid));
        assert!(prints_as(f64::from(rb.mean_error), *err));
        let decoded = [rb.position.as_slice(), rb.orientation.as_slice()].concat();
        for k in 0..7 {
            assert!(
                prints_as(f64::from(decoded[k]), v[k]),
                "frame {} field {k}: {decoded:?} vs {v:?}",
                p.frame_id
            );
        }
    }
    assert_eq!(f.labeled_markers.len(), p.labeled_markers.len());
    for (m, (model, marker, occ, pc, ms_, size, pos)) in
        f.labeled_markers.iter().zip(&p.labeled_markers)
    {
        assert_eq!(
            (
                m.model_id(),
                m.marker_id(),
                m.occluded(),
                m.point_cloud_solved(),
                m.model_solved()
            ),
            (*model, *marker, *occ, *pc, *ms_)
        );
        assert!(prints_as(f64::from(m.size), *size));
        assert!((0..3).all(|k| prints_as(f64::from(m.position[k]), pos[k])));
    }
    assert!(f.skeletons.is_empty() && f.force_plates.is_empty() && f.devices.is_empty());
}

#[test]
fn the_recorded_frame_file_matches_the_printout() {
    let f = frame("mocapframe_packet_v3.bin");
    let printed = printout();
    check_against_printout(&f, &printed[&162_734], 3_312_787.0);
    // Full precision, from python_natnet's test of the same packet.
    let rb = &f.rigid_bodies[0];
    assert_eq!(rb.position, [0.174_446_64, 1.447_131_4, -0.734_304]);
    assert_eq!(f.camera.unwrap().mid_exposure, 1_416_497_730_518);
    assert_eq!(f.labeled_markers[5].id, 50007);
    assert_eq!(f.labeled_markers[5].params, 18);
}

#[test]
fn every_captured_frame_the_printout_shows_matches_it() {
    let printed = printout();
    assert_eq!(printed.len(), 251);
    let frames: Vec<FrameOfData> = capture()
        .iter()
        .filter(|c| split_header(&c.payload).unwrap().0 == id::FRAMEOFDATA)
        .map(|c| match decode(&c.payload, V3).unwrap() {
            Message::FrameOfData(f) => *f,
            _ => unreachable!(),
        })
        .collect();
    assert_eq!(frames.len(), 518);
    let numbers: Vec<i32> = frames.iter().map(|f| f.frame_number).collect();
    assert_eq!(numbers, (162_734..=163_251).collect::<Vec<_>>());
    let mut checked = 0;
    for f in &frames {
        if let Some(p) = printed.get(&i64::from(f.frame_number)) {
            check_against_printout(f, p, 3_312_787.0);
            checked += 1;
        }
    }
    assert_eq!(checked, 251);
}

#[test]
fn every_captured_packet_decodes() {
    let packets = capture();
    assert_eq!(packets.len(), 550);
    let mut kinds = std::collections::BTreeMap::new();
    for c in &packets {
        let m = decode(&c.payload, V3).unwrap_or_else(|e| panic!("{:?}: {e}", c.src));
        *kinds.entry(m.kind()).or_insert(0) += 1;
    }
    assert_eq!(kinds["frame of data"], 518);
    assert_eq!(kinds["server info"], 2); // discovery reply + connect reply
    assert_eq!(kinds["model definitions"], 1);
    assert_eq!(kinds["echo request"] + kinds["echo response"], 18);
}

#[test]
fn occluded_and_natnet_2_frames_decode_whole() {
    let f = frame("mocapframe_packet_occluded_v3.bin");
    assert_eq!(f.frame_number, 269_007);
    assert_eq!(
        f.marker_sets
            .iter()
            .map(|m| m.name.as_str())
            .collect::<Vec<_>>(),
        ["FakeTree", "all"]
    );
    assert!(
        f.labeled_markers.iter().any(|m| m.occluded()),
        "{:?}",
        f.labeled_markers
    );

    let f = frame("mocapframe_packet_v2.bin");
    assert_eq!(f.frame_number, 109_238);
    assert!(f.camera.is_none() && f.latency.is_some());
    assert!(!f.rigid_bodies.is_empty() && !f.rigid_bodies[0].markers.is_empty());
    assert!(f.skeletons.iter().any(|s| s.rigid_bodies.len() == 21));
    assert!((f.timestamp - 910.3167).abs() < 1e-3);
}

#[test]
fn echo_packets_match_python_natnet() {
    let Message::EchoResponse(e) = decode(&packet("echoresponse_packet_v3.bin"), V3).unwrap()
    else {
        panic!()
    };
    assert_eq!(
        (e.client_timestamp, e.server_received),
        (278_554_190, 1_416_498_545_924)
    );
}
