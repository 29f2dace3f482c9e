//! HINT's simulated lab: a blimp, a motion-capture system, a participant who
//! gives cues, and the loop that joins them to the intent filter.
//!
//! Pure and seeded like the filter: no threads, files or clocks. Time is the
//! caller's: every `step` takes the time or the time step. The same pieces
//! run in-process ([`trial::run_trial`], used by `hint-experiment`) or behind
//! a bus (the live `hint-sim` process), because the participant is a state
//! machine that only observes and emits actions.

pub mod autopilot;
pub mod blimp;
pub mod config;
pub mod lab_scene;
pub mod mocap;
pub mod obstacles;
pub mod participant;
pub mod pointing;
pub mod seeds;
pub mod session;
pub mod speech;
pub mod trial;

pub use autopilot::AutopilotParams;
pub use blimp::{Blimp, BlimpParams, Drive, RadioYield};
pub use config::{ConfigError, SimConfig};
pub use lab_scene::LabScene;
pub use mocap::{Mocap, MocapParams, MocapSample};
pub use obstacles::{Circle, Collision, ContactTracker};
pub use participant::{
    Action, IntentPerception, Observation, Participant, ParticipantParams, ParticipantPhase,
    ParticipantTask, Strategy,
};
pub use pointing::{GestureReader, PointingParams};
pub use session::{run_session, SessionSetup, SessionTask};
pub use speech::{Recognizer, SpeechParams, Word};
pub use trial::{run_trial, CueKind, CueRecord, TrialError, TrialRecord, TrialSetup};
