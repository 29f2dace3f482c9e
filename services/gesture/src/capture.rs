//! Frames from a camera, a video file, an image sequence or an MJPEG stream
//! in a FIFO (OpenCV's VideoCapture), behind one trait so tests and the
//! service read alike. A camera that fails is reopened with backoff; a
//! corrupt frame is dropped. A FIFO is read as a camera: live (timed when
//! read), waited for while nobody writes into it, reopened when its writer
//! goes.

use hint_msgs::monotonic_ns;
use opencv::core::Mat;
use opencv::prelude::*;
use opencv::videoio::{self, VideoCapture};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// One frame and when it was taken.
pub struct Frame {
    pub image: Mat,
    /// `monotonic_ns()` when it was read: what the pose is looked up at.
    pub read_ns: u64,
    /// The gesture clock (seconds): the file's own timestamps for a video,
    /// so a hold lasts as long as in the recording whatever the speed it is
    /// processed at; the read time for a camera.
    pub t_s: f64,
}

pub enum Next {
    Frame(Frame),
    /// A frame that could not be decoded (logged by the caller, dropped).
    Corrupt(String),
    /// Nothing now (a camera being reopened): try again.
    Wait,
    /// The file or sequence is over.
    End,
}

pub trait FrameSource {
    fn next(&mut self) -> Next;
    fn describe(&self) -> String;
}

/// Where frames come from: a camera index ("0"), an MJPEG stream in a FIFO
/// (`fifo:PATH`), or a path OpenCV opens (a video file, or an image
/// sequence as a printf pattern: `frames/%03d.jpg`).
#[derive(Debug, Clone, PartialEq)]
pub enum SourceSpec {
    Camera(i32),
    Fifo(String),
    Path(String),
}

impl SourceSpec {
    pub fn parse(s: &str) -> Self {
        if let Some(path) = s.strip_prefix("fifo:") {
            return Self::Fifo(path.to_string());
        }
        match s.parse::<i32>() {
            Ok(i) if i >= 0 => Self::Camera(i),
            _ => Self::Path(s.to_string()),
        }
    }

    /// A camera or a FIFO: frames as they come, no end.
    pub fn is_live(&self) -> bool {
        !matches!(self, Self::Path(_))
    }
}

/// FFmpeg's options for a FIFO, unless the environment sets its own: read
/// the stream as it comes. By default FFmpeg first probes 5 MB of it
/// (seconds of a camera's MJPEG) and the frames then lag by as much.
pub const FIFO_FFMPEG_OPTIONS: &str = "probesize;32|analyzeduration;0|fflags;nobuffer";

/// Set [`FIFO_FFMPEG_OPTIONS`] for a FIFO source (once, at start, before
/// any thread runs: OpenCV reads the variable when it opens a stream).
pub fn prepare_fifo_options(spec: &SourceSpec) {
    const VAR: &str = "OPENCV_FFMPEG_CAPTURE_OPTIONS";
    if matches!(spec, SourceSpec::Fifo(_)) && std::env::var_os(VAR).is_none() {
        std::env::set_var(VAR, FIFO_FFMPEG_OPTIONS);
    }
}

/// A read end of the FIFO at `path` with a frame waiting in it (so a writer
/// is there), or None: missing, not a FIFO, or nobody wrote within `wait`.
/// The caller keeps it open until OpenCV has its own read end: the last
/// reader closing would break the writer's pipe.
fn fifo_with_a_writer(path: &str, wait: Duration) -> Option<std::fs::File> {
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    use std::os::unix::io::AsRawFd;
    if !std::fs::metadata(path).ok()?.file_type().is_fifo() {
        return None;
    }
    // Non-blocking: a plain open waits for a writer, for ever.
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .ok()?;
    let mut pfd = libc::pollfd {
        fd: f.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: poll(2) on one pollfd we own, for at most `wait`.
    let n = unsafe { libc::poll(&mut pfd, 1, wait.as_millis() as i32) };
    (n > 0 && pfd.revents & libc::POLLIN != 0).then_some(f)
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Requested capture size and rate (the camera may pick the nearest).
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    /// Reopening a lost camera: first wait, doubled up to the longest.
    pub retry_initial_s: f64,
    pub retry_max_s: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            fps: 15.0,
            retry_initial_s: 0.5,
            retry_max_s: 10.0,
        }
    }
}

impl CameraConfig {
    pub fn check(&self) -> Result<(), hint_runtime::OutOfRange> {
        hint_runtime::check_ranges(&[
            (
                "camera.width",
                self.width as f64,
                (16..=8192).contains(&self.width),
                "in [16, 8192]",
            ),
            (
                "camera.height",
                self.height as f64,
                (16..=8192).contains(&self.height),
                "in [16, 8192]",
            ),
            (
                "camera.fps",
                self.fps,
                self.fps > 0.0 && self.fps <= 240.0,
                "in (0, 240]",
            ),
            (
                "camera.retry_initial_s",
                self.retry_initial_s,
                self.retry_initial_s > 0.0,
                "> 0 s",
            ),
            (
                "camera.retry_max_s",
                self.retry_max_s,
                self.retry_max_s >= self.retry_initial_s,
                "≥ retry_initial_s",
            ),
        ])
    }
}

/// Doubling waits between reopen attempts, reset by a good frame.
#[derive(Debug)]
pub struct Backoff {
    initial: Duration,
    max: Duration,
    next: Duration,
    until: Option<Instant>,
}

impl Backoff {
    pub fn new(initial_s: f64, max_s: f64) -> Self {
        let initial = Duration::from_secs_f64(initial_s);
        Self {
            initial,
            max: Duration::from_secs_f64(max_s),
            next: initial,
            until: None,
        }
    }
    /// Start the next wait; returns its length.
    pub fn fail(&mut self) -> Duration {
        let wait = self.next;
        self.until = Some(Instant::now() + wait);
        self.next = (self.next * 2).min(self.max);
        wait
    }
    pub fn waiting(&self) -> bool {
        self.until.is_some_and(|u| Instant::now() < u)
    }
    pub fn succeed(&mut self) {
        self.next = self.initial;
        self.until = None;
    }
}

/// OpenCV's VideoCapture on a camera or a path.
pub struct OpencvSource {
    spec: SourceSpec,
    camera: CameraConfig,
    cap: Option<VideoCapture>,
    backoff: Backoff,
    /// Whether the camera had been open: its loss is logged once.
    was_open: bool,
    /// Consecutive failed reads of an open camera.
    failed_reads: u32,
    /// A file's position at its last failed read.
    last_failed_pos: Option<f64>,
    frames: u64,
    started: Instant,
}

impl OpencvSource {
    pub fn new(spec: SourceSpec, camera: CameraConfig) -> Self {
        let backoff = Backoff::new(camera.retry_initial_s, camera.retry_max_s);
        Self {
            spec,
            camera,
            cap: None,
            backoff,
            was_open: false,
            failed_reads: 0,
            last_failed_pos: None,
            frames: 0,
            started: Instant::now(),
        }
    }

    fn open(&mut self) -> opencv::Result<Option<VideoCapture>> {
        let cap = match &self.spec {
            SourceSpec::Camera(i) => {
                // V4L2 only: CAP_ANY also tries gphoto2, which loads every camera
                // driver it has on each attempt (seconds per retry).
                let mut cap = VideoCapture::new(*i, videoio::CAP_V4L2)?;
                if cap.is_opened()? {
                    cap.set(videoio::CAP_PROP_FRAME_WIDTH, self.camera.width as f64)?;
                    cap.set(videoio::CAP_PROP_FRAME_HEIGHT, self.camera.height as f64)?;
                    cap.set(videoio::CAP_PROP_FPS, self.camera.fps)?;
                }
                cap
            }
            SourceSpec::Fifo(p) => {
                // Opened by OpenCV only once a writer is there: its own open
                // would wait for one, and the loop with it.
                let Some(_probe) = fifo_with_a_writer(p, Duration::from_millis(200)) else {
                    return Ok(None);
                };
                VideoCapture::from_file(p, videoio::CAP_FFMPEG)?
            }
            SourceSpec::Path(p) => VideoCapture::from_file(p, videoio::CAP_ANY)?,
        };
        Ok(cap.is_opened()?.then_some(cap))
    }

    fn lost(&mut self, why: &str) -> Next {
        self.cap = None;
        let wait = self.backoff.fail();
        if self.was_open {
            warn!(source = %self.describe(), why, retry_in_s = wait.as_secs_f64(), "camera lost; reopening with backoff");
            self.was_open = false;
        } else {
            warn!(source = %self.describe(), why, retry_in_s = wait.as_secs_f64(), "camera not available; retrying");
        }
        Next::Wait
    }
}

impl FrameSource for OpencvSource {
    fn describe(&self) -> String {
        match &self.spec {
            SourceSpec::Camera(i) => format!("camera {i}"),
            SourceSpec::Fifo(p) => format!("fifo {p}"),
            SourceSpec::Path(p) => p.clone(),
        }
    }

    fn next(&mut self) -> Next {
        // A FIFO is read as a camera: missing or silent is waited for.
        let is_camera = self.spec.is_live();
        if self.cap.is_none() {
            if self.backoff.waiting() {
                return Next::Wait;
            }
            match self.open() {
                Ok(Some(cap)) => {
                    info!(source = %self.describe(), "capture open");
                    self.cap = Some(cap);
                    self.was_open = true;
                    self.failed_reads = 0;
                }
                Ok(None) if is_camera => return self.lost("cannot open"),
                Err(e) if is_camera => return self.lost(&e.to_string()),
                Ok(None) => {
                    warn!(source = %self.describe(), "cannot open the video or image sequence");
                    return Next::End;
                }
                Err(e) => {
                    warn!(source = %self.describe(), error = %e, "cannot open the video or image sequence");
                    return Next::End;
                }
            }
        }
        let cap = self.cap.as_mut().expect("opened above");
        let mut image = Mat::default();
        let read = cap.read(&mut image);
        let read_ns = monotonic_ns();
        match read {
            Ok(true) if !image.empty() => {}
            Ok(_) if !is_camera => {
                // A file: the end, unless a frame in the middle failed to
                // decode (its position moved on but the count did not end).
                // A read that fails where the last one failed is stuck: the end.
                let pos = cap.get(videoio::CAP_PROP_POS_FRAMES).unwrap_or(0.0);
                let count = cap.get(videoio::CAP_PROP_FRAME_COUNT).unwrap_or(0.0);
                if count > 0.0 && pos < count && self.last_failed_pos != Some(pos) {
                    self.last_failed_pos = Some(pos);
                    return Next::Corrupt(format!("frame {pos} of {count} could not be read"));
                }
                return Next::End;
            }
            Ok(_) if matches!(self.spec, SourceSpec::Fifo(_)) => {
                // The writer went (the end of its stream): wait for the next.
                return self.lost("the FIFO's writer closed it");
            }
            Ok(_) | Err(_) => {
                self.failed_reads += 1;
                if self.failed_reads >= 5 {
                    return self.lost("no frame from an open camera");
                }
                return Next::Corrupt("the camera gave an empty frame".into());
            }
        }
        if image.typ() != opencv::core::CV_8UC3 {
            return Next::Corrupt(format!("frame of type {} (not 8-bit BGR)", image.typ()));
        }
        self.failed_reads = 0;
        self.backoff.succeed();
        self.frames += 1;
        let t_s = if is_camera {
            self.started.elapsed().as_secs_f64()
        } else {
            // The file's timestamp; an image sequence has none, so its
            // frames are spaced at the configured rate.
            let ms = cap.get(videoio::CAP_PROP_POS_MSEC).unwrap_or(0.0);
            if ms > 0.0 {
                ms / 1000.0
            } else {
                (self.frames - 1) as f64 / self.camera.fps
            }
        };
        Next::Frame(Frame {
            image,
            read_ns,
            t_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_number_is_a_camera_and_anything_else_a_path() {
        assert_eq!(SourceSpec::parse("0"), SourceSpec::Camera(0));
        assert_eq!(SourceSpec::parse("2"), SourceSpec::Camera(2));
        assert_eq!(
            SourceSpec::parse("clip.avi"),
            SourceSpec::Path("clip.avi".into())
        );
        assert_eq!(
            SourceSpec::parse("f/%03d.jpg"),
            SourceSpec::Path("f/%03d.jpg".into())
        );
    }

    #[test]
    fn the_backoff_doubles_up_to_its_longest_and_resets_on_success() {
        let mut b = Backoff::new(0.5, 2.0);
        let waits: Vec<f64> = (0..4).map(|_| b.fail().as_secs_f64()).collect();
        assert_eq!(waits, vec![0.5, 1.0, 2.0, 2.0]);
        assert!(b.waiting());
        b.succeed();
        assert!(!b.waiting());
        assert_eq!(b.fail().as_secs_f64(), 0.5);
    }

    #[test]
    fn a_missing_camera_is_retried_not_fatal() {
        // No camera 97 on any test machine.
        let mut s = OpencvSource::new(
            SourceSpec::Camera(97),
            CameraConfig {
                retry_initial_s: 0.05,
                retry_max_s: 0.1,
                ..CameraConfig::default()
            },
        );
        assert!(matches!(s.next(), Next::Wait));
        assert!(
            matches!(s.next(), Next::Wait),
            "still waiting out the backoff"
        );
        std::thread::sleep(Duration::from_millis(80));
        assert!(matches!(s.next(), Next::Wait));
        assert!(s.backoff.next.as_secs_f64() >= 0.1);
    }

    #[test]
    fn a_corrupt_image_in_a_sequence_is_dropped_and_the_rest_read() {
        use opencv::core::{Scalar, Vector, CV_8UC3};
        let dir = std::env::temp_dir().join(format!("hint-gesture-seq-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let img = Mat::new_rows_cols_with_default(48, 64, CV_8UC3, Scalar::all(90.0)).unwrap();
        for i in [0, 2, 3] {
            assert!(opencv::imgcodecs::imwrite(
                dir.join(format!("{i:03}.jpg")),
                &img,
                &Vector::new()
            )
            .unwrap());
        }
        std::fs::write(dir.join("001.jpg"), [0x5au8; 3000]).unwrap();
        let pattern = dir.join("%03d.jpg").display().to_string();
        let mut s = OpencvSource::new(SourceSpec::Path(pattern), CameraConfig::default());
        let (mut frames, mut corrupt, mut ended) = (0, 0, false);
        for _ in 0..50 {
            match s.next() {
                Next::Frame(f) => {
                    assert_eq!(f.image.cols(), 64);
                    frames += 1;
                }
                Next::Corrupt(_) => corrupt += 1,
                Next::Wait => {}
                Next::End => {
                    ended = true;
                    break;
                }
            }
        }
        std::fs::remove_dir_all(&dir).ok();
        assert!(
            ended,
            "the sequence ends ({frames} frames, {corrupt} corrupt)"
        );
        assert!((1..=2).contains(&corrupt), "{corrupt} corrupt");
        assert!(frames >= 2, "{frames} frames");
    }

    #[test]
    fn a_fifo_is_a_camera_waited_for_until_a_writer_streams_into_it_and_after_it_goes() {
        use opencv::core::{Scalar, Vector, CV_8UC3};
        use std::io::Write;
        assert_eq!(
            SourceSpec::parse("fifo:/run/cam.mjpeg"),
            SourceSpec::Fifo("/run/cam.mjpeg".into())
        );
        prepare_fifo_options(&SourceSpec::Fifo(String::new()));
        let dir = std::env::temp_dir().join(format!("hint-gesture-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cam.mjpeg");
        let camera = CameraConfig {
            retry_initial_s: 0.01,
            retry_max_s: 0.01,
            ..CameraConfig::default()
        };
        let mut s = OpencvSource::new(SourceSpec::Fifo(path.display().to_string()), camera);
        // Not there yet: waited for, not the end.
        assert!(matches!(s.next(), Next::Wait));
        let c = std::ffi::CString::new(path.display().to_string()).unwrap();
        // SAFETY: mkfifo(3) on a NUL-terminated path of the test's own.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        std::thread::sleep(Duration::from_millis(20));
        // There, but nobody writes: still waited for (the open does not block).
        assert!(matches!(s.next(), Next::Wait));
        let img = Mat::new_rows_cols_with_default(48, 64, CV_8UC3, Scalar::all(90.0)).unwrap();
        let mut jpeg = Vector::<u8>::new();
        opencv::imgcodecs::imencode(".jpg", &img, &mut jpeg, &Vector::new()).unwrap();
        let jpeg = jpeg.to_vec();
        let writer = {
            let path = path.clone();
            std::thread::spawn(move || {
                let mut f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
                for _ in 0..8 {
                    if f.write_all(&jpeg).is_err() {
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(30));
                }
            })
        };
        let (mut frames, mut waits) = (0, 0);
        for _ in 0..400 {
            std::thread::sleep(Duration::from_millis(5));
            match s.next() {
                Next::Frame(f) => {
                    assert_eq!(f.image.cols(), 64);
                    frames += 1;
                }
                Next::Wait if frames > 0 => {
                    waits += 1;
                    break;
                }
                Next::Wait => {}
                Next::Corrupt(_) => {}
                Next::End => panic!("a FIFO never ends"),
            }
        }
        writer.join().unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert!(frames >= 4, "{frames} frames of 8");
        assert_eq!(waits, 1, "the writer's end is waited out as a lost camera");
    }

    #[test]
    fn a_missing_file_ends_the_source() {
        let mut s = OpencvSource::new(
            SourceSpec::Path("/nonexistent/clip.avi".into()),
            CameraConfig::default(),
        );
        assert!(matches!(s.next(), Next::End));
    }
}
