//! NatNet 4.x has no real recording here: these packets are written byte by
//! byte from the layout the official SDK documents in its samples
//! (`NatNetClient.py` / `PacketClient.cpp` of SDK 4.x): 4.0 = the 3.x frame
//! plus a precision timestamp; 4.1 adds a byte size after every section's
//! count, an asset section after the skeletons, and a byte size after every
//! data description's type.

use hint_mocap::natnet::{decode, DataDescription, DecodeError, Message, Version};

/// Little-endian bytes, written by hand (the crate has no frame encoder).
#[derive(Default)]
struct Bytes(Vec<u8>);

/// `fn i32(self, v: i32) -> Self` and so on: `v` appended little-endian.
macro_rules! little_endian {
    ($($t:ident),*) => {
        $(
            fn $t(self, v: $t) -> Self {
                self.raw(&v.to_le_bytes())
            }
        )*
    };
}

impl Bytes {
    little_endian! {
        i16, i32, u32, u64, f64
    }
    fn f32s(mut self, v: &[f32]) -> Self {
        for x in v {
            self.0.extend(x.to_le_bytes());
        }
        self
    }
    fn cstr(mut self, s: &str) -> Self {
        self.0.extend(s.as_bytes());
        self.0.push(0);
        self
    }
    fn raw(mut self, b: &[u8]) -> Self {
        self.0.extend(b);
        self
    }
    /// A 4.1 section: count, byte size, entries.
    fn section(self, count: i32, entries: Bytes) -> Self {
        self.i32(count).i32(entries.0.len() as i32).raw(&entries.0)
    }
    fn packet(self, id: u16) -> Vec<u8> {
        let mut out = id.to_le_bytes().to_vec();
        out.extend((self.0.len() as u16).to_le_bytes());
        out.extend(self.0);
        out
    }
}

fn rigid_body(id: i32, pos: [f32; 3], q: [f32; 4], params: i16) -> Bytes {
    Bytes::default()
        .i32(id)
        .f32s(&pos)
        .f32s(&q)
        .f32s(&[0.0004])
        .i16(params)
}

fn suffix(b: Bytes, precision: bool) -> Bytes {
    let b = b
        .u32(0)
        .u32(0)
        .f64(12.5)
        .u64(1_000_000)
        .u64(1_010_000)
        .u64(1_020_000);
    let b = if precision {
        b.u32(1_700_000_000).u32(0x8000_0000)
    } else {
        b
    };
    b.i16(0).i32(0)
}

fn frame_4_1(rb_params: i16, bad_size: bool) -> Vec<u8> {
    let rb = rigid_body(5, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0], rb_params);
    let rb_len = rb.0.len() as i32;
    let asset = Bytes::default()
        .i32(9)
        .i32(1)
        .raw(&rigid_body(90, [0.5; 3], [0.0, 0.0, 0.0, 1.0], 1).0)
        .i32(1)
        .i32(0x0009_0001)
        .f32s(&[0.1, 0.2, 0.3, 0.014])
        .i16(2)
        .f32s(&[0.0001]);
    let labeled = Bytes::default()
        .i32(0x0005_0001)
        .f32s(&[1.0, 2.1, 3.0, 0.02])
        .i16(10)
        .f32s(&[0.0002]);
    let mut b = Bytes::default()
        .i32(777)
        .section(
            1,
            Bytes::default().cstr("Blimp").i32(1).f32s(&[1.0, 2.1, 3.0]),
        )
        .section(0, Bytes::default());
    b = if bad_size {
        b.i32(1).i32(rb_len + 4).raw(&rb.0).i32(0)
    } else {
        b.section(1, rb)
    };
    let b = b
        .section(0, Bytes::default())
        .section(1, asset)
        .section(1, labeled)
        .section(0, Bytes::default())
        .section(0, Bytes::default());
    suffix(b, true).packet(7)
}

#[test]
fn a_natnet_4_1_frame_with_section_sizes_and_an_asset_decodes() {
    let Message::FrameOfData(f) = decode(&frame_4_1(1, false), Version::new(4, 1)).unwrap() else {
        panic!()
    };
    assert_eq!(f.frame_number, 777);
    assert_eq!(f.marker_sets[0].name, "Blimp");
    let rb = f.rigid_body(5).unwrap();
    assert_eq!((rb.position, rb.tracking_valid()), ([1.0, 2.0, 3.0], true));
    assert_eq!(f.assets.len(), 1);
    assert_eq!((f.assets[0].id, f.assets[0].rigid_bodies[0].id), (9, 90));
    assert_eq!(f.assets[0].markers[0].marker_id(), 1);
    assert_eq!(f.labeled_markers[0].model_id(), 5);
    assert_eq!(f.precision_timestamp, Some((1_700_000_000, 0x8000_0000)));
    assert_eq!(f.camera.unwrap().system_latency_ticks(), 20_000);
    assert_eq!((f.end_of_data, f.trailing_bytes), (Some(0), 0));
}

#[test]
fn a_natnet_4_1_section_whose_size_disagrees_is_refused() {
    let e = decode(&frame_4_1(1, true), Version::new(4, 1)).unwrap_err();
    assert!(
        matches!(
            e,
            DecodeError::SectionSize {
                section: "rigid bodies",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_natnet_3_frame_read_as_4_1_is_refused_not_misread() {
    let p = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/fixtures/natnet/python_natnet/mocapframe_packet_v3.bin"),
    )
    .unwrap();
    assert!(decode(&p, Version::new(4, 1)).is_err());
}

#[test]
fn a_natnet_4_0_frame_is_the_3_layout_plus_a_precision_timestamp() {
    let b = Bytes::default()
        .i32(41)
        .i32(0) // marker sets
        .i32(0) // other markers
        .i32(1)
        .raw(&rigid_body(3, [0.1, 0.2, 0.3], [0.0, 0.0, 0.0, 1.0], 0).0)
        .i32(0) // skeletons
        .i32(0) // labeled markers
        .i32(0) // force plates
        .i32(0); // devices
    let p = suffix(b, true).packet(7);
    let Message::FrameOfData(f) = decode(&p, Version::new(4, 0)).unwrap() else {
        panic!()
    };
    assert!(!f.rigid_body(3).unwrap().tracking_valid());
    assert_eq!(f.precision_timestamp, Some((1_700_000_000, 0x8000_0000)));
    assert_eq!((f.end_of_data, f.trailing_bytes), (Some(0), 0));
    // Read as 3.x, the 8 precision bytes shift the params and end-of-data words.
    let Message::FrameOfData(f3) = decode(&p, Version::new(3, 0)).unwrap() else {
        panic!()
    };
    assert_eq!(f3.trailing_bytes, 8);
}

#[test]
fn natnet_4_1_model_definitions_are_sized_and_an_unknown_type_is_skipped() {
    let rb = Bytes::default()
        .cstr("SBlimp")
        .i32(4)
        .i32(-1)
        .f32s(&[0.0; 3])
        .i32(2)
        .f32s(&[0.1, 0.0, 0.0, -0.1, 0.0, 0.0])
        .i32(0)
        .i32(0)
        .cstr("front")
        .cstr("back");
    let asset = Bytes::default()
        .cstr("SomeAsset")
        .i32(1)
        .i32(12)
        .i32(0)
        .i32(0);
    let body = Bytes::default()
        .i32(2)
        .i32(1)
        .i32(rb.0.len() as i32)
        .raw(&rb.0)
        .i32(6)
        .i32(asset.0.len() as i32)
        .raw(&asset.0);
    let Message::ModelDef(m) = decode(&body.packet(5), Version::new(4, 1)).unwrap() else {
        panic!()
    };
    assert_eq!(m.rigid_body_id("SBlimp"), Some(4));
    let DataDescription::RigidBody(d) = &m.descriptions[0] else {
        panic!()
    };
    assert_eq!(d.markers[1].name.as_deref(), Some("back"));
    assert!(matches!(
        m.descriptions[1],
        DataDescription::Skipped { kind: 6, .. }
    ));
}
