//! Shared by the integration tests: the real recordings and readers for
//! the capture and the SDK printout (small, so no crate is needed).
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;

/// `shared/fixtures/natnet/python_natnet`, beside the repository.
pub fn fixtures() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/fixtures/natnet/python_natnet");
    assert!(dir.is_dir(), "fixtures not found at {}", dir.display());
    dir
}

pub fn packet(name: &str) -> Vec<u8> {
    std::fs::read(fixtures().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

pub fn packet_files() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(fixtures())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".bin"))
        .collect();
    names.sort();
    names
}

/// One UDP datagram of the capture.
#[derive(Debug, Clone)]
pub struct Captured {
    /// Seconds since the capture's first packet.
    pub t: f64,
    pub src: ([u8; 4], u16),
    pub dst: ([u8; 4], u16),
    pub payload: Vec<u8>,
}

fn u32_at(d: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(d[o..o + 4].try_into().unwrap())
}

/// The UDP datagrams of `raw/traffic.pcapng` (Ethernet, IPv4), in order.
/// pcapng: blocks of (type, length, body, length); enhanced packet blocks
/// (type 6) carry the frame after a 20-byte header; the interface block's
/// `if_tsresol` option (code 9) gives the timestamp unit.
pub fn capture() -> Vec<Captured> {
    let d = std::fs::read(fixtures().join("raw/traffic.pcapng")).unwrap();
    let mut out = Vec::new();
    let mut off = 0;
    let mut ts_per_s = 1e6;
    let mut first: Option<f64> = None;
    while off + 12 <= d.len() {
        let (kind, len) = (u32_at(&d, off), u32_at(&d, off + 4) as usize);
        assert!(len >= 12 && off + len <= d.len(), "bad block at {off}");
        let body = &d[off + 8..off + len - 4];
        match kind {
            1 => {
                assert_eq!(
                    u16::from_le_bytes([body[0], body[1]]),
                    1,
                    "Ethernet link type"
                );
                let mut o = 8;
                while o + 4 <= body.len() {
                    let code = u16::from_le_bytes([body[o], body[o + 1]]);
                    let olen = u16::from_le_bytes([body[o + 2], body[o + 3]]) as usize;
                    if code == 0 {
                        break;
                    }
                    if code == 9 {
                        let r = body[o + 4];
                        ts_per_s = if r & 0x80 == 0 {
                            10f64.powi(r as i32)
                        } else {
                            2f64.powi((r & 0x7f) as i32)
                        };
                    }
                    o += 4 + olen.div_ceil(4) * 4;
                }
            }
            6 => {
                let ts = (u64::from(u32_at(body, 4)) << 32 | u64::from(u32_at(body, 8))) as f64
                    / ts_per_s;
                let cap = u32_at(body, 12) as usize;
                let frame = &body[20..20 + cap];
                let ip = &frame[14..];
                assert_eq!(u16::from_be_bytes([frame[12], frame[13]]), 0x0800, "IPv4");
                let ihl = usize::from(ip[0] & 0x0f) * 4;
                if ip[9] != 17 {
                    continue;
                }
                let udp = &ip[ihl..];
                let ulen = usize::from(u16::from_be_bytes([udp[4], udp[5]]));
                let t0 = *first.get_or_insert(ts);
                out.push(Captured {
                    t: ts - t0,
                    src: (
                        ip[12..16].try_into().unwrap(),
                        u16::from_be_bytes([udp[0], udp[1]]),
                    ),
                    dst: (
                        ip[16..20].try_into().unwrap(),
                        u16::from_be_bytes([udp[2], udp[3]]),
                    ),
                    payload: udp[8..ulen].to_vec(),
                });
            }
            _ => {}
        }
        off += len;
    }
    out
}

/// model id, marker id, occluded, pc solved, model solved, size, pos
pub type PrintedMarker = (i32, i32, bool, bool, bool, f64, [f64; 3]);

/// What the SDK's SampleClient printed for one frame (2 decimals).
#[derive(Debug, Clone, Default)]
pub struct PrintedFrame {
    pub frame_id: i64,
    pub timestamp: f64,
    pub software_latency_ms: f64,
    pub system_latency_ms: f64,
    pub other_markers: Vec<[f64; 3]>,
    /// id, error, valid, [x y z qx qy qz qw]
    pub rigid_bodies: Vec<(i32, f64, bool, [f64; 7])>,
    pub labeled_markers: Vec<PrintedMarker>,
}

fn num_after(line: &str, key: &str) -> f64 {
    let rest = &line[line.find(key).unwrap() + key.len()..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|_| panic!("number after {key} in {line}"))
}

fn floats(s: &str) -> Vec<f64> {
    s.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect()
}

/// Every frame block of `raw/SampleClient_output.txt`, by frame id.
pub fn printout() -> BTreeMap<i64, PrintedFrame> {
    let text = std::fs::read_to_string(fixtures().join("raw/SampleClient_output.txt")).unwrap();
    let mut frames = BTreeMap::new();
    let mut cur: Option<PrintedFrame> = None;
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        if let Some(id) = line.strip_prefix("FrameID : ") {
            if let Some(f) = cur.take() {
                frames.insert(f.frame_id, f);
            }
            cur = Some(PrintedFrame {
                frame_id: id.trim().parse().unwrap(),
                ..Default::default()
            });
            continue;
        }
        let Some(f) = cur.as_mut() else { continue };
        if line.starts_with("Timestamp : ") {
            f.timestamp = num_after(line, "Timestamp : ");
        } else if line.starts_with("Software latency : ") {
            f.software_latency_ms = num_after(line, "Software latency : ");
        } else if line.starts_with("System latency : ") {
            f.system_latency_ms = num_after(line, "System latency : ");
        } else if line.starts_with("Other Marker ") && line.contains(" : ") {
            let v = floats(line.split(" : ").nth(1).unwrap());
            f.other_markers.push([v[0], v[1], v[2]]);
        } else if line.starts_with("Rigid Body [ID=") {
            let id = num_after(line, "ID=") as i32;
            let err = num_after(line, "Error=");
            let valid = num_after(line, "Valid=") != 0.0;
            lines.next(); // the column names
            let v = floats(lines.next().unwrap());
            f.rigid_bodies.push((id, err, valid, v.try_into().unwrap()));
        } else if line.starts_with("Labeled Marker [") {
            let pos = &line[line.find("[pos=").unwrap() + 5..line.len() - 1];
            let p = floats(pos);
            f.labeled_markers.push((
                num_after(line, "ModelID=") as i32,
                num_after(line, "MarkerID=") as i32,
                num_after(line, "Occluded=") != 0.0,
                num_after(line, "PCSolved=") != 0.0,
                num_after(line, "ModelSolved=") != 0.0,
                num_after(line, "[size="),
                [p[0], p[1], p[2]],
            ));
        }
    }
    if let Some(f) = cur {
        frames.insert(f.frame_id, f);
    }
    frames
}

/// `printf("%.2f")` of `decoded` could have printed `printed`.
pub fn prints_as(decoded: f64, printed: f64) -> bool {
    (decoded - printed).abs() <= 0.005 + 1e-9
}

/// Bytes of one rigid body in a NatNet 3 frame: id, position, orientation,
/// mean error, params.
const RIGID_BODY_V3_LEN: usize = 38;

fn i32_at(d: &[u8], o: usize) -> i32 {
    i32::from_le_bytes(d[o..o + 4].try_into().unwrap())
}

/// Where a NatNet 3 frame packet's rigid-body count is: after the header,
/// the frame number, the marker sets (name, count, xyz each) and the other
/// markers (count, xyz each).
fn rigid_body_section(p: &[u8]) -> usize {
    let mut o = 8;
    let sets = i32_at(p, o);
    o += 4;
    for _ in 0..sets {
        o += p[o..].iter().position(|&b| b == 0).unwrap() + 1;
        o += 4 + 12 * i32_at(p, o) as usize;
    }
    o + 4 + 12 * i32_at(p, o) as usize
}

/// A NatNet 3 frame packet edited in place: its rigid bodies are those
/// `edit` leaves of the recorded ones (their bytes);
/// the rest of the frame and the header's size follow.
pub fn with_rigid_bodies(p: &[u8], edit: impl FnOnce(&mut Vec<Vec<u8>>)) -> Vec<u8> {
    let o = rigid_body_section(p);
    let n = i32_at(p, o) as usize;
    let start = o + 4;
    let end = start + n * RIGID_BODY_V3_LEN;
    let mut bodies: Vec<Vec<u8>> = p[start..end]
        .chunks(RIGID_BODY_V3_LEN)
        .map(<[u8]>::to_vec)
        .collect();
    edit(&mut bodies);
    let mut out = p[..o].to_vec();
    out.extend((bodies.len() as i32).to_le_bytes());
    out.extend(bodies.concat());
    out.extend(&p[end..]);
    let size = u16::try_from(out.len() - 4).unwrap();
    out[2..4].copy_from_slice(&size.to_le_bytes());
    out
}

/// The recorded body's bytes again, as body `id` moved by `offset` (Motive's axes).
pub fn moved_copy(recorded: &[u8], id: i32, offset: [f32; 3]) -> Vec<u8> {
    let f = |k: usize| f32::from_le_bytes(recorded[k..k + 4].try_into().unwrap());
    let mut b = recorded.to_vec();
    b[..4].copy_from_slice(&id.to_le_bytes());
    for (k, d) in offset.iter().enumerate() {
        let at = 4 + 4 * k;
        b[at..at + 4].copy_from_slice(&(f(at) + d).to_le_bytes());
    }
    b
}
