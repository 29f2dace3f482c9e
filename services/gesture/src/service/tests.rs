//! The gesture loop in-process on a mock clock: a scripted source (frames
//! stamped on the clock, or a video's own timestamps), scripted eyes (what
//! they see is what the test sets), the hints on a private domain. The
//! hold, the models' retry and a video's pacing are decided on the time
//! the test sets, not slept.

use super::*;
use crate::classify::Gesture;
use hint_bus::{TopicPublisher, TopicSubscriber};
use hint_msgs::{topics, DirectionalHint, Pose};
use hint_service::testing::TestDomain;
use hint_service::{Harness, MockClock};
use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::rc::Rc;

const MS: Duration = Duration::from_millis(1);
/// A 15 fps camera's frame period, rounded to whole milliseconds.
const FRAME: Duration = Duration::from_millis(67);
/// The image's right, the world east under the default calibration.
const RIGHT: [f64; 2] = [1.0, 0.0];

/// What the scripted source gives next: a camera frame (stamped on the
/// clock when read), a video frame at its own time, or nothing yet.
#[derive(Clone, Copy)]
enum Script {
    Camera,
    Video(f64),
    End,
}

struct ScriptedSource {
    clock: MockClock,
    script: Rc<RefCell<VecDeque<Script>>>,
}

impl FrameSource for ScriptedSource {
    fn next(&mut self) -> Next {
        let now = self.clock.now_ns();
        let t_s = match self.script.borrow_mut().pop_front() {
            None => return Next::Wait,
            Some(Script::End) => return Next::End,
            Some(Script::Camera) => now as f64 / 1e9,
            Some(Script::Video(t_s)) => t_s,
        };
        Next::Frame(Frame {
            image: Mat::default(),
            read_ns: now,
            t_s,
        })
    }

    fn describe(&self) -> String {
        "scripted".into()
    }
}

/// A gesture and its image direction, or no hand.
type Seeing = Option<(Gesture, [f64; 2])>;

/// Sees `seeing`; counts its looks.
#[derive(Clone, Default)]
struct ScriptedEyes {
    seeing: Rc<Cell<Seeing>>,
    looks: Rc<Cell<u32>>,
}

impl Eyes for ScriptedEyes {
    fn look(&mut self, _image: &Mat, cfg: &GestureConfig) -> anyhow::Result<Sight> {
        self.looks.set(self.looks.get() + 1);
        let seeing = self.seeing.get();
        Ok(Sight {
            hands: Vec::new(),
            gesture: seeing.map(|(g, _)| g),
            image_direction: seeing.map(|(_, d)| d),
            world_direction: seeing.map(|(_, d)| cfg.calibration.image_to_world(d)),
            confidence: 0.9,
            disagreeing: Vec::new(),
        })
    }
}

struct World {
    script: Rc<RefCell<VecDeque<Script>>>,
    eyes: ScriptedEyes,
    /// How often the models were asked for.
    opens: Rc<Cell<u32>>,
    poses: TopicPublisher<Pose>,
    hints: TopicSubscriber<DirectionalHint>,
    /// Last: the ports above close before the domain is swept.
    _bus: TestDomain,
}

impl World {
    fn feed(&self, frames: impl IntoIterator<Item = Script>) {
        self.script.borrow_mut().extend(frames);
    }

    fn hints(&self) -> Vec<DirectionalHint> {
        std::iter::from_fn(|| self.hints.receive().unwrap()).collect()
    }
}

/// The loop on `cfg` on a private domain; its models load on the
/// `failing_opens + 1`-th try.
fn gesture(
    name: &str,
    cfg: GestureConfig,
    realtime: bool,
    failing_opens: u32,
) -> (Harness<GestureService>, World) {
    let bus = TestDomain::new("hint-gesture", &format!("gesture-{name}"));
    let clock = MockClock::default();
    let script = Rc::new(RefCell::new(VecDeque::new()));
    let source = ScriptedSource {
        clock: clock.clone(),
        script: script.clone(),
    };
    let eyes = ScriptedEyes::default();
    let opens = Rc::new(Cell::new(0));
    let (e, o) = (eyes.clone(), opens.clone());
    let open: OpenEyes = Box::new(move |_: &GestureConfig| {
        o.set(o.get() + 1);
        anyhow::ensure!(o.get() > failing_opens, "no models here (test)");
        Ok(Box::new(e.clone()) as Box<dyn Eyes>)
    });
    let (service, ports) = GestureService::open(
        bus.service(),
        cfg,
        Box::new(source),
        open,
        realtime,
        clock.now_ns(),
    )
    .unwrap();
    let world = World {
        script,
        eyes,
        opens,
        poses: bus.test().publisher(&topics::POSE).unwrap(),
        hints: bus.test().subscriber(&topics::DIRECTIONAL_HINT).unwrap(),
        _bus: bus,
    };
    (Harness::new(service, ports, clock), world)
}

/// The loop's configuration with a video for its source.
fn video() -> GestureConfig {
    GestureConfig {
        source: "clip.avi".into(),
        ..GestureConfig::default()
    }
}

/// A frame every `FRAME` for `n` frames, with a fresh pose beside each;
/// the hints that came of them.
fn camera_frames(h: &mut Harness<GestureService>, w: &World, n: usize) -> Vec<DirectionalHint> {
    let mut hints = Vec::new();
    for _ in 0..n {
        let pose = Pose::tracked([1.0, 2.0, 1.0], [0.0; 3], 0.0);
        w.poses.publish_stamped(pose, h.clock.now_ns()).unwrap();
        w.feed([Script::Camera]);
        h.step(FRAME).unwrap();
        hints.extend(w.hints());
    }
    hints
}

#[test]
fn a_gesture_held_half_a_second_on_the_clock_is_one_hint_with_the_pose_of_its_frame() {
    let (mut h, w) = gesture("hold", GestureConfig::default(), false, 0);
    w.eyes.seeing.set(Some((Gesture::OpenHand, RIGHT)));
    // Frames 0.067 s apart: the hold (0.5 s) is complete at the 9th frame,
    // 8 periods (0.536 s) after the first, not before.
    assert!(camera_frames(&mut h, &w, 8).is_empty());
    let hints = camera_frames(&mut h, &w, 1);
    assert_eq!(hints.len(), 1, "{hints:?}");
    let hint = hints[0];
    assert_eq!(
        hint.position,
        [1.0, 2.0],
        "the pose published beside the frame"
    );
    // The camera's top is world +x, the robot faces +x: the image's right is
    // the robot's right, (0, 1) in the command frame.
    assert!(
        (hint.direction[1] - 1.0).abs() < 1e-9,
        "{:?}",
        hint.direction
    );
    // Held on: nothing during the 2 s refractory period, one more after it.
    // The 30th frame after the hint is 2.01 s after it: a new hold begins,
    // complete 8 frames later.
    assert!(camera_frames(&mut h, &w, 29).is_empty());
    assert!(camera_frames(&mut h, &w, 8).is_empty());
    assert_eq!(camera_frames(&mut h, &w, 1).len(), 1);
    assert_eq!(h.service.hints_published(), 2);
    assert_eq!(w.eyes.looks.get(), 47);
}

#[test]
fn a_gesture_held_with_no_pose_near_its_frame_gives_no_hint() {
    let (mut h, w) = gesture("nopose", GestureConfig::default(), false, 0);
    // The only pose is 0.67 s older than the frame that completes the hold.
    w.poses
        .publish_stamped(Pose::tracked([0.0; 3], [0.0; 3], 0.0), h.clock.now_ns())
        .unwrap();
    h.step(FRAME).unwrap();
    w.eyes.seeing.set(Some((Gesture::IndexPointing, RIGHT)));
    for _ in 0..9 {
        w.feed([Script::Camera]);
        h.step(FRAME).unwrap();
    }
    assert!(w.hints().is_empty());
    assert_eq!(h.service.hints_published(), 0);
}

#[test]
fn missing_models_are_retried_every_ten_seconds_on_the_clock() {
    let (mut h, w) = gesture("models", GestureConfig::default(), false, 2);
    w.feed([Script::Camera]);
    h.step(MS).unwrap();
    assert_eq!(w.opens.get(), 1);
    h.step(9_998 * MS).unwrap();
    assert_eq!(w.opens.get(), 1, "not before 10 s");
    h.step(2 * MS).unwrap();
    assert_eq!(w.opens.get(), 2);
    assert_eq!(h.service.counts().frames, 0, "no frame read without models");
    h.step(10_000 * MS).unwrap();
    assert_eq!(w.opens.get(), 3, "found on the third try");
    assert_eq!(h.service.counts().frames, 1);
    assert_eq!(w.eyes.looks.get(), 1);
    h.step(10_000 * MS).unwrap();
    assert_eq!(w.opens.get(), 3, "opened once for good");
}

#[test]
fn a_realtime_video_frame_waits_for_its_own_time_and_the_end_ends_the_loop() {
    let (mut h, w) = gesture("paced", video(), true, 0);
    w.feed([Script::Video(0.0), Script::Video(0.1), Script::End]);
    h.step(MS).unwrap();
    assert_eq!(w.eyes.looks.get(), 1, "the first frame is due at once");
    h.step(MS).unwrap();
    assert_eq!(h.service.counts().frames, 2, "the second is read ...");
    assert_eq!(w.eyes.looks.get(), 1, "... but not looked at before 0.1 s");
    assert_eq!(h.service.deadline_ns(), h.clock.now_ns() + 99_000_000);
    h.step(98 * MS).unwrap();
    assert_eq!(w.eyes.looks.get(), 1);
    h.step(MS).unwrap();
    assert_eq!(w.eyes.looks.get(), 2, "looked at on its time");
    assert!(!h.service.ended());
    h.step(MS).unwrap();
    assert!(h.service.ended(), "the video is over");
}

#[test]
fn without_realtime_a_video_is_read_as_fast_as_it_comes() {
    let (mut h, w) = gesture("fast", video(), false, 0);
    w.feed((0..5).map(|i| Script::Video(i as f64)));
    for _ in 0..5 {
        h.step(MS).unwrap();
    }
    assert_eq!(w.eyes.looks.get(), 5, "a frame per turn, whatever its time");
}
