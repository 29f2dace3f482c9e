//! NAT_MODELDEF: what the server tracks, by name and id (marker sets, rigid
//! bodies, skeletons, force plates, devices, cameras; assets in 4.1).
//!
//! NatNet 4.1 puts each description's byte size after its type, so a type
//! this client does not know is skipped by its size. Before 4.1 there is no
//! size, and an unknown type ends the decoding with an error.

use super::{DecodeError, Reader, Version};

#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyMarker {
    /// Marker position in the body's frame.
    pub offset: [f32; 3],
    pub required_label: i32,
    /// NatNet 4.0+.
    pub name: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyDescription {
    pub name: String,
    pub id: i32,
    pub parent_id: i32,
    pub offset: [f32; 3],
    /// NatNet 3.0+ (before, markers came with every frame).
    pub markers: Vec<RigidBodyMarker>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum DataDescription {
    MarkerSet {
        name: String,
        marker_names: Vec<String>,
    },
    RigidBody(RigidBodyDescription),
    Skeleton {
        name: String,
        id: i32,
        rigid_bodies: Vec<RigidBodyDescription>,
    },
    ForcePlate {
        id: i32,
        serial: String,
        channel_names: Vec<String>,
    },
    Device {
        id: i32,
        name: String,
        serial: String,
        channel_names: Vec<String>,
    },
    Camera {
        name: String,
        position: [f32; 3],
        orientation: [f32; 4],
    },
    /// A 4.1 description this client does not decode (assets, newer types),
    /// skipped by its declared size.
    Skipped {
        kind: i32,
        size: usize,
    },
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelDefinitions {
    pub descriptions: Vec<DataDescription>,
}

impl ModelDefinitions {
    pub fn decode(payload: &[u8], version: Version) -> Result<Self, DecodeError> {
        let mut r = Reader::new(payload);
        // Each description takes at least its 4-byte type.
        let n = r.count("model definition count", 4)?;
        let mut descriptions = Vec::with_capacity(n);
        for _ in 0..n {
            let kind = r.i32("data description type")?;
            let d = if version.at_least(4, 1) {
                let size = r.count("data description size", 1)?;
                let mut sub = r.sub(size, "data description")?;
                match read_description(&mut sub, kind, version)? {
                    Some(d) => {
                        if sub.remaining() != 0 {
                            return Err(DecodeError::SectionSize {
                                section: "data description",
                                declared: size as i32,
                                consumed: size - sub.remaining(),
                            });
                        }
                        d
                    }
                    None => DataDescription::Skipped { kind, size },
                }
            } else {
                read_description(&mut r, kind, version)?.ok_or_else(|| {
                    DecodeError::UnknownDescription {
                        kind,
                        version: version.to_string(),
                    }
                })?
            };
            descriptions.push(d);
        }
        super::text::no_trailing(&r, "model definitions")?;
        Ok(Self { descriptions })
    }

    pub fn rigid_bodies(&self) -> impl Iterator<Item = &RigidBodyDescription> {
        self.descriptions.iter().filter_map(|d| match d {
            DataDescription::RigidBody(rb) => Some(rb),
            _ => None,
        })
    }

    /// The id of the rigid body called `name` (Motive's asset name, exact).
    pub fn rigid_body_id(&self, name: &str) -> Option<i32> {
        self.rigid_bodies()
            .find(|rb| rb.name == name)
            .map(|rb| rb.id)
    }
}

fn names(r: &mut Reader<'_>, field: &'static str) -> Result<Vec<String>, DecodeError> {
    // Each name is at least its NUL.
    let n = r.count(field, 1)?;
    r.list(n, |r| r.cstr(field))
}

fn rigid_body(r: &mut Reader<'_>, version: Version) -> Result<RigidBodyDescription, DecodeError> {
    let name = if version.major >= 2 {
        r.cstr("rigid body name")?
    } else {
        String::new()
    };
    let id = r.i32("rigid body id")?;
    let parent_id = r.i32("rigid body parent id")?;
    let offset = r.vec3("rigid body offset")?;
    let mut markers = Vec::new();
    if version.major >= 3 {
        // 12 bytes of position + 4 of label per marker.
        let n = r.count("rigid body marker count", 16)?;
        let offsets = r.list(n, |r| r.vec3("rigid body marker position"))?;
        let labels = r.list(n, |r| r.i32("rigid body marker label"))?;
        let names = if version.major >= 4 {
            r.list(n, |r| r.cstr("rigid body marker name").map(Some))?
        } else {
            vec![None; n]
        };
        markers = offsets
            .into_iter()
            .zip(labels)
            .zip(names)
            .map(|((offset, required_label), name)| RigidBodyMarker {
                offset,
                required_label,
                name,
            })
            .collect();
    }
    Ok(RigidBodyDescription {
        name,
        id,
        parent_id,
        offset,
        markers,
    })
}

/// `None` for a type this client does not know.
fn read_description(
    r: &mut Reader<'_>,
    kind: i32,
    version: Version,
) -> Result<Option<DataDescription>, DecodeError> {
    Ok(Some(match kind {
        0 => DataDescription::MarkerSet {
            name: r.cstr("marker set name")?,
            marker_names: names(r, "marker set marker names")?,
        },
        1 => DataDescription::RigidBody(rigid_body(r, version)?),
        2 => {
            let name = r.cstr("skeleton name")?;
            let id = r.i32("skeleton id")?;
            // A rigid body description takes at least 1 + 4 + 4 + 12 bytes.
            let n = r.count("skeleton rigid body count", 21)?;
            let rigid_bodies = r.list(n, |r| rigid_body(r, version))?;
            DataDescription::Skeleton {
                name,
                id,
                rigid_bodies,
            }
        }
        3 => {
            let id = r.i32("force plate id")?;
            let serial = r.cstr("force plate serial")?;
            // width, length, origin[3], calibration 12x12, corners 4x3
            r.skip(4 * (2 + 3 + 144 + 12), "force plate geometry")?;
            r.i32("force plate type")?;
            r.i32("force plate channel data type")?;
            let channel_names = names(r, "force plate channel names")?;
            DataDescription::ForcePlate {
                id,
                serial,
                channel_names,
            }
        }
        4 => {
            let id = r.i32("device id")?;
            let name = r.cstr("device name")?;
            let serial = r.cstr("device serial")?;
            r.i32("device type")?;
            r.i32("device channel data type")?;
            let channel_names = names(r, "device channel names")?;
            DataDescription::Device {
                id,
                name,
                serial,
                channel_names,
            }
        }
        5 => DataDescription::Camera {
            name: r.cstr("camera name")?,
            position: r.vec3("camera position")?,
            orientation: r.quat("camera orientation")?,
        },
        _ => return Ok(None),
    }))
}
