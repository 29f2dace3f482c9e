//! NAT_FRAMEOFDATA: one mocap frame.
//!
//! Field order and version gates as in the SDK's `PacketClient.cpp` and
//! `NatNetClient.py`: frame number; marker sets; "other" markers; rigid
//! bodies; skeletons (2.1+); assets (4.1+); labeled markers (2.3+); force
//! plates (2.9+); devices (2.11+); then the suffix: latency (2.x only),
//! timecode, timestamp (f64 from 2.7), camera timestamps (3.0+), precision
//! timestamp (4.0+), frame params, and the end-of-data word. From 4.1 every
//! section's count is followed by its size in bytes, which is checked.

use super::{DecodeError, Reader, Version};

#[derive(Debug, Clone, PartialEq)]
pub struct MarkerSet {
    pub name: String,
    pub markers: Vec<[f32; 3]>,
}

/// A marker of a rigid body as NatNet 2.x sent it with every frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyMarker {
    pub position: [f32; 3],
    pub id: i32,
    pub size: f32,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    pub id: i32,
    /// Metres, in the server's axes (Motive: Y up unless set otherwise).
    pub position: [f32; 3],
    /// Quaternion `[qx, qy, qz, qw]`, server's axes.
    pub orientation: [f32; 4],
    /// NatNet 2.x only.
    pub markers: Vec<RigidBodyMarker>,
    /// Mean marker error, metres (2.0+).
    pub mean_error: f32,
    /// Bit 0: tracked this frame (2.6+; older versions: always tracked).
    pub params: i16,
}

impl RigidBody {
    pub fn tracking_valid(&self) -> bool {
        self.params & 0x01 != 0
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    pub id: i32,
    pub rigid_bodies: Vec<RigidBody>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabeledMarker {
    /// Model id in the high 16 bits, marker id in the low 16.
    pub id: i32,
    pub position: [f32; 3],
    pub size: f32,
    /// Bit 0 occluded, 1 point-cloud solved, 2 model solved, 3 has model,
    /// 4 unlabeled, 5 active (2.6+).
    pub params: i16,
    /// Metres (3.0+).
    pub residual: f32,
}

impl LabeledMarker {
    pub fn model_id(&self) -> i32 {
        self.id >> 16
    }
    pub fn marker_id(&self) -> i32 {
        self.id & 0xffff
    }
    pub fn occluded(&self) -> bool {
        self.params & 0x01 != 0
    }
    pub fn point_cloud_solved(&self) -> bool {
        self.params & 0x02 != 0
    }
    pub fn model_solved(&self) -> bool {
        self.params & 0x04 != 0
    }
}

/// An asset (NatNet 4.1+): its rigid bodies and markers.
#[derive(Debug, Clone, PartialEq)]
pub struct Asset {
    pub id: i32,
    pub rigid_bodies: Vec<RigidBody>,
    pub markers: Vec<LabeledMarker>,
}

/// A force plate's or device's analog channels for this frame.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogDevice {
    pub id: i32,
    pub channels: Vec<Vec<f32>>,
}

/// Camera-clock timestamps (NatNet 3.0+), in ticks of the server's
/// `high_res_clock_frequency`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CameraTimestamps {
    pub mid_exposure: u64,
    pub data_received: u64,
    pub transmit: u64,
}

impl CameraTimestamps {
    /// Motive's "system latency": mid-exposure to transmit.
    pub fn system_latency_ticks(&self) -> u64 {
        self.transmit.saturating_sub(self.mid_exposure)
    }
    /// Motive's "software latency": camera data received to transmit.
    pub fn software_latency_ticks(&self) -> u64 {
        self.transmit.saturating_sub(self.data_received)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct FrameOfData {
    pub frame_number: i32,
    pub marker_sets: Vec<MarkerSet>,
    pub other_markers: Vec<[f32; 3]>,
    pub rigid_bodies: Vec<RigidBody>,
    pub skeletons: Vec<Skeleton>,
    pub assets: Vec<Asset>,
    pub labeled_markers: Vec<LabeledMarker>,
    pub force_plates: Vec<AnalogDevice>,
    pub devices: Vec<AnalogDevice>,
    /// NatNet 2.x's latency float (units not documented by the SDK).
    pub latency: Option<f32>,
    pub timecode: u32,
    pub timecode_subframe: u32,
    /// Seconds since Motive started streaming.
    pub timestamp: f64,
    pub camera: Option<CameraTimestamps>,
    /// NatNet 4.0+: (seconds, fractional seconds) of the precision clock.
    pub precision_timestamp: Option<(u32, u32)>,
    /// Bit 0 recording, bit 1 tracked models changed.
    pub params: i16,
    /// The end-of-data word (0 from every Motive seen), if present.
    pub end_of_data: Option<i32>,
    /// Bytes after the end-of-data word: tolerated (a newer Motive may
    /// append fields), but reported.
    pub trailing_bytes: usize,
}

impl FrameOfData {
    pub fn rigid_body(&self, id: i32) -> Option<&RigidBody> {
        self.rigid_bodies.iter().find(|rb| rb.id == id)
    }

    pub fn tracked_models_changed(&self) -> bool {
        self.params & 0x02 != 0
    }

    pub fn decode(payload: &[u8], v: Version) -> Result<Self, DecodeError> {
        let mut r = Reader::new(payload);
        let frame_number = r.i32("frame number")?;
        let marker_sets = section(&mut r, v, "marker sets", 5, |r| {
            let name = r.cstr("marker set name")?;
            let n = r.count("marker set marker count", 12)?;
            let markers = r.list(n, |r| r.vec3("marker set marker"))?;
            Ok(MarkerSet { name, markers })
        })?;
        let other_markers = section(&mut r, v, "other markers", 12, |r| r.vec3("other marker"))?;
        let rigid_bodies = section(&mut r, v, "rigid bodies", 32, |r| rigid_body(r, v))?;
        let skeletons = if v.at_least(2, 1) {
            section(&mut r, v, "skeletons", 8, |r| {
                let id = r.i32("skeleton id")?;
                let n = r.count("skeleton rigid body count", 32)?;
                let rigid_bodies = r.list(n, |r| rigid_body(r, v))?;
                Ok(Skeleton { id, rigid_bodies })
            })?
        } else {
            Vec::new()
        };
        let assets = if v.at_least(4, 1) {
            section(&mut r, v, "assets", 12, |r| {
                let id = r.i32("asset id")?;
                let n = r.count("asset rigid body count", 38)?;
                let rigid_bodies = r.list(n, |r| {
                    Ok(RigidBody {
                        id: r.i32("asset rigid body id")?,
                        position: r.vec3("asset rigid body position")?,
                        orientation: r.quat("asset rigid body orientation")?,
                        markers: Vec::new(),
                        mean_error: r.f32("asset rigid body error")?,
                        params: r.i16("asset rigid body params")?,
                    })
                })?;
                let n = r.count("asset marker count", 26)?;
                let markers = r.list(n, |r| labeled_marker(r, v))?;
                Ok(Asset {
                    id,
                    rigid_bodies,
                    markers,
                })
            })?
        } else {
            Vec::new()
        };
        let labeled_markers = if v.at_least(2, 3) {
            section(&mut r, v, "labeled markers", 20, |r| labeled_marker(r, v))?
        } else {
            Vec::new()
        };
        let force_plates = if v.at_least(2, 9) {
            section(&mut r, v, "force plates", 8, analog)?
        } else {
            Vec::new()
        };
        let devices = if v.at_least(2, 11) {
            section(&mut r, v, "devices", 8, analog)?
        } else {
            Vec::new()
        };
        let latency = if v.major < 3 {
            Some(r.f32("latency")?)
        } else {
            None
        };
        let timecode = r.u32("timecode")?;
        let timecode_subframe = r.u32("timecode subframe")?;
        let timestamp = if v.at_least(2, 7) {
            r.f64("timestamp")?
        } else {
            f64::from(r.f32("timestamp")?)
        };
        let camera = if v.major >= 3 {
            Some(CameraTimestamps {
                mid_exposure: r.u64("camera mid-exposure timestamp")?,
                data_received: r.u64("camera data received timestamp")?,
                transmit: r.u64("transmit timestamp")?,
            })
        } else {
            None
        };
        let precision_timestamp = if v.major >= 4 {
            Some((
                r.u32("precision timestamp seconds")?,
                r.u32("precision timestamp fraction")?,
            ))
        } else {
            None
        };
        let params = r.i16("frame params")?;
        let end_of_data = if r.remaining() >= 4 {
            Some(r.i32("end of data")?)
        } else {
            None
        };
        Ok(Self {
            frame_number,
            marker_sets,
            other_markers,
            rigid_bodies,
            skeletons,
            assets,
            labeled_markers,
            force_plates,
            devices,
            latency,
            timecode,
            timecode_subframe,
            timestamp,
            camera,
            precision_timestamp,
            params,
            end_of_data,
            trailing_bytes: r.remaining(),
        })
    }
}

/// A counted list of entries; from 4.1 the count is followed by the
/// section's byte size, and the entries must fill it exactly.
fn section<T>(
    r: &mut Reader<'_>,
    v: Version,
    name: &'static str,
    min_entry: usize,
    mut entry: impl FnMut(&mut Reader<'_>) -> Result<T, DecodeError>,
) -> Result<Vec<T>, DecodeError> {
    let n = r.count(name, min_entry)?;
    if v.at_least(4, 1) {
        let size_raw = r.i32(name)?;
        let size = usize::try_from(size_raw).map_err(|_| DecodeError::NegativeCount {
            field: name,
            count: size_raw,
            offset: r.position() - 4,
        })?;
        let mut sub = r.sub(size, name)?;
        let out = sub.list(n, &mut entry)?;
        if sub.remaining() != 0 {
            return Err(DecodeError::SectionSize {
                section: name,
                declared: size_raw,
                consumed: size - sub.remaining(),
            });
        }
        Ok(out)
    } else {
        r.list(n, entry)
    }
}

fn rigid_body(r: &mut Reader<'_>, v: Version) -> Result<RigidBody, DecodeError> {
    let id = r.i32("rigid body id")?;
    let position = r.vec3("rigid body position")?;
    let orientation = r.quat("rigid body orientation")?;
    let mut markers = Vec::new();
    if v.major < 3 && v.major != 0 {
        let per_marker = if v.major >= 2 { 20 } else { 12 };
        let n = r.count("rigid body marker count", per_marker)?;
        let positions = r.list(n, |r| r.vec3("rigid body marker position"))?;
        let (ids, sizes) = if v.major >= 2 {
            let ids = r.list(n, |r| r.i32("rigid body marker id"))?;
            let sizes = r.list(n, |r| r.f32("rigid body marker size"))?;
            (ids, sizes)
        } else {
            (vec![0; n], vec![0.0; n])
        };
        markers = positions
            .into_iter()
            .zip(ids)
            .zip(sizes)
            .map(|((position, id), size)| RigidBodyMarker { position, id, size })
            .collect();
    }
    let mean_error = if v.major >= 2 {
        r.f32("rigid body mean error")?
    } else {
        0.0
    };
    let params = if v.at_least(2, 6) {
        r.i16("rigid body params")?
    } else {
        1
    };
    Ok(RigidBody {
        id,
        position,
        orientation,
        markers,
        mean_error,
        params,
    })
}

fn labeled_marker(r: &mut Reader<'_>, v: Version) -> Result<LabeledMarker, DecodeError> {
    Ok(LabeledMarker {
        id: r.i32("labeled marker id")?,
        position: r.vec3("labeled marker position")?,
        size: r.f32("labeled marker size")?,
        params: if v.at_least(2, 6) {
            r.i16("labeled marker params")?
        } else {
            0
        },
        residual: if v.major >= 3 {
            r.f32("labeled marker residual")?
        } else {
            0.0
        },
    })
}

fn analog(r: &mut Reader<'_>) -> Result<AnalogDevice, DecodeError> {
    let id = r.i32("analog device id")?;
    let n = r.count("analog channel count", 4)?;
    let channels = r.list(n, |r| {
        let frames = r.count("analog frame count", 4)?;
        r.list(frames, |r| r.f32("analog value"))
    })?;
    Ok(AnalogDevice { id, channels })
}
