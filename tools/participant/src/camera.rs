//! The lab camera as a pointing person shows up in it: the real hand photos
//! (../shared/fixtures/images, read from there) turned so that, through the
//! lab's gesture calibration, they point the way the person means, on a
//! plain square frame of the photo's background colour, streamed as MJPEG
//! into a FIFO that `hint-gesture` opens as its video source (OpenCV's
//! FFmpeg backend), at the camera's rate. Between gestures the frame is the
//! plain background: a camera never stops sending.
//!
//! The FIFO is written on a thread of its own: opening it waits for the
//! reader, and a reader that falls behind or restarts (kill -9) blocks or
//! breaks the write, never the person's loop. After a broken pipe the
//! thread opens the FIFO again and waits for the next reader.

use anyhow::{bail, Context, Result};
use image::{codecs::jpeg::JpegEncoder, Rgb, RgbImage};
use serde::Deserialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// The photos and the direction a person reads off each (degrees, 0 = the
/// image's right, counter-clockwise positive), as services/gesture labels
/// them: the fingertip-to-knuckle line of each extended finger, averaged.
pub const HAND_PHOTOS: [(&str, f64); 2] = [("handSrc.jpg", -3.0), ("handDst.jpg", -19.0)];

/// JPEG quality of the frames (a webcam's MJPEG is about this).
const QUALITY: u8 = 85;

/// What the participant needs of hint-gesture's config: how the image maps
/// to the world, and the camera's rate. Every other key is the service's.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(default)]
pub struct GestureCalibration {
    pub calibration: Calibration,
    pub camera: Camera,
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(default)]
pub struct Calibration {
    /// World heading (degrees, CCW from +x) of "towards the image's top".
    pub camera_yaw_deg: f64,
    /// The image is mirrored left-right.
    pub mirrored: bool,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(default)]
pub struct Camera {
    pub fps: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Self { fps: 15.0 }
    }
}

impl GestureCalibration {
    pub fn load(path: &Path) -> Result<Self> {
        let c: Self = hint_runtime::load_toml(path)?;
        if !(c.camera.fps > 0.0 && c.camera.fps <= 240.0) {
            bail!(
                "{}: camera.fps = {} (in (0, 240])",
                path.display(),
                c.camera.fps
            );
        }
        Ok(c)
    }

    /// The image angle (degrees CCW from the image's right, y up) that the
    /// gesture calibration reads as world heading `world_deg` (CCW from +x).
    /// hint-gesture maps the image's top to `camera_yaw_deg` and its right to
    /// 90° clockwise of that, after undoing a mirror.
    pub fn image_angle_deg(&self, world_deg: f64) -> f64 {
        let unmirrored = world_deg - self.calibration.camera_yaw_deg + 90.0;
        let a = if self.calibration.mirrored {
            180.0 - unmirrored
        } else {
            unmirrored
        };
        a.rem_euclid(360.0)
    }
}

/// One hand photo, decoded, with its direction and background.
pub struct HandPhoto {
    pub name: &'static str,
    image: RgbImage,
    /// The direction a person reads off it (degrees, as [`HAND_PHOTOS`]).
    pub direction_deg: f64,
    background: Rgb<u8>,
}

impl HandPhoto {
    /// Every photo of [`HAND_PHOTOS`] from `dir`.
    pub fn load_all(dir: &Path) -> Result<Vec<Self>> {
        HAND_PHOTOS
            .iter()
            .map(|&(name, direction_deg)| {
                let path = dir.join(name);
                let image = image::open(&path)
                    .with_context(|| format!("reading the hand photo {}", path.display()))?
                    .to_rgb8();
                let background = border_mean(&image);
                Ok(Self {
                    name,
                    image,
                    direction_deg,
                    background,
                })
            })
            .collect()
    }

    /// The square frame's side: the photo's diagonal, so that it fits at any turn.
    pub fn frame_side(&self) -> u32 {
        (self.image.width() as f64)
            .hypot(self.image.height() as f64)
            .ceil() as u32
    }

    /// The photo turned so its hand points at `image_deg` (degrees CCW from
    /// the image's right), centred on the square frame, the rest plain background.
    pub fn pointing(&self, image_deg: f64) -> RgbImage {
        let side = self.frame_side();
        let turn = (image_deg - self.direction_deg).to_radians();
        let (s, c) = turn.sin_cos();
        let (w, h) = (self.image.width() as f64, self.image.height() as f64);
        let half = side as f64 / 2.0;
        RgbImage::from_fn(side, side, |u, v| {
            // Output pixel → the photo: undo the turn, counter-clockwise as
            // seen (y up), about the centres.
            let (x, y_up) = (u as f64 + 0.5 - half, half - (v as f64 + 0.5));
            let (px, py_up) = (c * x + s * y_up, -s * x + c * y_up);
            bilinear(&self.image, px + w / 2.0 - 0.5, h / 2.0 - py_up - 0.5)
                .unwrap_or(self.background)
        })
    }

    /// The plain frame: no hand in view.
    pub fn blank(&self) -> RgbImage {
        RgbImage::from_pixel(self.frame_side(), self.frame_side(), self.background)
    }
}

/// The mean colour of the photo's outermost pixels: what a wider view of the
/// same scene would most likely show beyond its edges.
fn border_mean(img: &RgbImage) -> Rgb<u8> {
    let (w, h) = (img.width(), img.height());
    let mut sum = [0.0f64; 3];
    let mut n = 0.0;
    let edge = (0..w)
        .flat_map(|x| [(x, 0), (x, h - 1)])
        .chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]));
    for (x, y) in edge {
        let p = img.get_pixel(x, y);
        for (s, &v) in sum.iter_mut().zip(p.0.iter()) {
            *s += v as f64;
        }
        n += 1.0;
    }
    Rgb(sum.map(|s| (s / n).round() as u8))
}

/// The photo at (x, y) in pixel centres, linearly interpolated; None outside.
fn bilinear(img: &RgbImage, x: f64, y: f64) -> Option<Rgb<u8>> {
    let (w, h) = (img.width() as f64, img.height() as f64);
    if x < -0.5 || y < -0.5 || x > w - 0.5 || y > h - 0.5 {
        return None;
    }
    let (x, y) = (x.clamp(0.0, w - 1.0), y.clamp(0.0, h - 1.0));
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = (
        (x0 + 1).min(img.width() - 1),
        (y0 + 1).min(img.height() - 1),
    );
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let (a, b, c, d) = (
        img.get_pixel(x0, y0).0,
        img.get_pixel(x1, y0).0,
        img.get_pixel(x0, y1).0,
        img.get_pixel(x1, y1).0,
    );
    let mut out = [0u8; 3];
    for i in 0..3 {
        let top = a[i] as f64 * (1.0 - fx) + b[i] as f64 * fx;
        let bottom = c[i] as f64 * (1.0 - fx) + d[i] as f64 * fx;
        out[i] = (top * (1.0 - fy) + bottom * fy).round() as u8;
    }
    Some(Rgb(out))
}

pub fn jpeg(img: &RgbImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    JpegEncoder::new_with_quality(&mut bytes, QUALITY)
        .encode_image(img)
        .expect("encoding an RGB image in memory");
    bytes
}

/// The frame the camera sends now, shared with the writer thread.
type Shown = Arc<Mutex<Arc<Vec<u8>>>>;

/// The camera feed: the current frame, written into the FIFO at the
/// camera's rate by a thread of its own.
pub struct CameraFeed {
    shown: Shown,
}

impl CameraFeed {
    /// Creates the FIFO at `path` if it is not there, and starts writing
    /// `first` into it at `fps` once a reader opens it.
    pub fn start(path: PathBuf, fps: f64, first: Vec<u8>) -> Result<Self> {
        make_fifo(&path)?;
        let shown: Shown = Arc::new(Mutex::new(Arc::new(first)));
        let feed = shown.clone();
        std::thread::Builder::new()
            .name("camera".into())
            .spawn(move || write_frames(&path, fps, &feed))
            .context("starting the camera thread")?;
        Ok(Self { shown })
    }

    /// From the next frame on, the camera sends `jpeg`.
    pub fn show(&self, jpeg: Vec<u8>) {
        *self
            .shown
            .lock()
            .expect("the camera thread never panics holding it") = Arc::new(jpeg);
    }
}

fn make_fifo(path: &Path) -> Result<()> {
    use std::os::unix::fs::FileTypeExt;
    if let Ok(m) = std::fs::metadata(path) {
        if m.file_type().is_fifo() {
            return Ok(());
        }
        bail!("--camera {}: exists and is not a FIFO", path.display());
    }
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes())
        .context("--camera: a path without NUL bytes")?;
    // SAFETY: mkfifo(3) on a NUL-terminated path we own.
    let rc = unsafe { libc::mkfifo(c.as_ptr(), 0o600) };
    let err = std::io::Error::last_os_error();
    if rc != 0 && err.kind() != std::io::ErrorKind::AlreadyExists {
        return Err(err).with_context(|| format!("--camera: mkfifo {}", path.display()));
    }
    Ok(())
}

/// For ever: open the FIFO (waiting for a reader), write the shown frame
/// every 1/fps, and after a broken pipe (the reader went) open it again.
fn write_frames(path: &Path, fps: f64, shown: &Shown) {
    let period = Duration::from_secs_f64(1.0 / fps);
    loop {
        let mut fifo = match std::fs::OpenOptions::new().write(true).open(path) {
            Ok(f) => f,
            Err(e) => {
                warn!(path = %path.display(), error = %e, "cannot open the camera FIFO; retrying in 1 s");
                std::thread::sleep(Duration::from_secs(1));
                continue;
            }
        };
        info!(path = %path.display(), fps, "camera streaming");
        let mut next = Instant::now();
        loop {
            let frame = shown.lock().expect("never poisoned").clone();
            if let Err(e) = fifo.write_all(&frame) {
                warn!(error = %e, "the camera's reader went away; waiting for the next");
                break;
            }
            next += period;
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            } else {
                // A reader that fell behind: no catching up with old frames.
                next = now;
            }
        }
    }
}

/// The person's hand in front of the camera: raised pointing one way for
/// a while, then lowered (the plain frame again). Photos alternate from one
/// gesture to the next.
pub struct PointingHand {
    feed: CameraFeed,
    photos: Vec<HandPhoto>,
    calibration: GestureCalibration,
    hold_s: f64,
    blank: Vec<u8>,
    lowered_at: Option<f64>,
    gestures: usize,
}

impl PointingHand {
    /// Loads the photos and the calibration and starts the camera (the
    /// plain frame until the first gesture).
    pub fn open(fifo: PathBuf, gesture_config: &Path, photos: &Path, hold_s: f64) -> Result<Self> {
        let calibration = GestureCalibration::load(gesture_config)?;
        let photos = HandPhoto::load_all(photos)?;
        let blank = jpeg(&photos[0].blank());
        let feed = CameraFeed::start(fifo, calibration.camera.fps, blank.clone())?;
        Ok(Self {
            feed,
            photos,
            calibration,
            hold_s,
            blank,
            lowered_at: None,
            gestures: 0,
        })
    }

    /// Raise a hand at `now` pointing along `world` (world frame).
    pub fn point(&mut self, now: f64, world: nalgebra::Vector2<f64>) {
        let world_deg = world.y.atan2(world.x).to_degrees();
        let image_deg = self.calibration.image_angle_deg(world_deg);
        let photo = &self.photos[self.gestures % self.photos.len()];
        self.gestures += 1;
        self.feed.show(jpeg(&photo.pointing(image_deg)));
        self.lowered_at = Some(now + self.hold_s);
        info!(
            world_deg,
            image_deg,
            photo = photo.name,
            hold_s = self.hold_s,
            "point"
        );
    }

    /// Lower the hand once it has been held long enough.
    pub fn tick(&mut self, now: f64) {
        if self.lowered_at.is_some_and(|t| now >= t) {
            self.feed.show(self.blank.clone());
            self.lowered_at = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal(yaw: f64, mirrored: bool) -> GestureCalibration {
        GestureCalibration {
            calibration: Calibration {
                camera_yaw_deg: yaw,
                mirrored,
            },
            camera: Camera::default(),
        }
    }

    /// hint-gesture's reading of an image angle (its calibration module,
    /// written out): up ↦ yaw, right ↦ 90° clockwise of it, after a mirror.
    fn world_deg_read(c: &GestureCalibration, image_deg: f64) -> f64 {
        let (dx, dy_down) = (image_deg.to_radians().cos(), -image_deg.to_radians().sin());
        let right = if c.calibration.mirrored { -dx } else { dx };
        let up = -dy_down;
        let (s, co) = c.calibration.camera_yaw_deg.to_radians().sin_cos();
        let w = [up * co + right * s, up * s - right * co];
        w[1].atan2(w[0]).to_degrees()
    }

    fn same_angle(a: f64, b: f64) -> bool {
        ((a - b + 540.0).rem_euclid(360.0) - 180.0).abs() < 1e-9
    }

    #[test]
    fn the_image_angle_reads_back_as_the_world_direction_meant() {
        for (yaw, mirrored) in [(0.0, false), (90.0, false), (90.0, true), (-35.0, true)] {
            let c = cal(yaw, mirrored);
            for world in (0..360).step_by(30).map(|d| d as f64) {
                let img = c.image_angle_deg(world);
                assert!(
                    same_angle(world_deg_read(&c, img), world),
                    "yaw {yaw}, mirrored {mirrored}: world {world}° drawn at {img}°"
                );
            }
        }
        // Camera top = world +y (north): pointing north is up in the image.
        assert!(same_angle(cal(90.0, false).image_angle_deg(90.0), 90.0));
        // ... and east (world +x) is the image's right.
        assert!(same_angle(cal(90.0, false).image_angle_deg(0.0), 0.0));
    }

    /// A made-up "photo": a bar from the centre to the right edge, bright on
    /// dark, labelled as pointing at 0°.
    fn bar() -> HandPhoto {
        let image = RgbImage::from_fn(64, 48, |x, y| {
            if x >= 32 && (22..26).contains(&y) {
                Rgb([250, 250, 250])
            } else {
                Rgb([20, 30, 40])
            }
        });
        HandPhoto {
            name: "bar",
            background: border_mean(&image),
            image,
            direction_deg: 0.0,
        }
    }

    #[test]
    fn a_turned_photo_points_where_asked_on_a_plain_square_frame() {
        let p = bar();
        assert_eq!(p.frame_side(), 80);
        // Turned to point up: the bar runs from the centre to the top.
        let up = p.pointing(90.0);
        assert_eq!((up.width(), up.height()), (80, 80));
        assert!(up.get_pixel(40, 15).0[0] > 200, "above the centre: the bar");
        assert!(up.get_pixel(40, 65).0[0] < 60, "below it: none");
        assert!(
            up.get_pixel(55, 40).0[0] < 60,
            "to the right: none any more"
        );
        // The corners the turn uncovers are the background.
        assert_eq!(*up.get_pixel(0, 0), p.background);
        assert_eq!(*p.blank().get_pixel(40, 40), p.background);
        // Turned to point down-left (225°).
        let dl = p.pointing(225.0);
        assert!(
            dl.get_pixel(28, 52).0[0] > 200,
            "{:?}",
            dl.get_pixel(28, 52)
        );
        assert!(dl.get_pixel(52, 28).0[0] < 60);
    }

    #[test]
    fn the_real_photos_load_from_the_shared_fixtures() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/fixtures/images");
        let photos = HandPhoto::load_all(&dir).unwrap();
        assert_eq!(photos.len(), 2);
        assert_eq!(photos[0].frame_side(), 800);
        let frame = jpeg(&photos[0].pointing(123.0));
        assert_eq!(&frame[..2], &[0xff, 0xd8], "a JPEG");
    }
}
