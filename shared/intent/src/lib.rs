//! HINT's intent filter.
//!
//! A person's cues (pushes, spoken or pointed directions) are evidence about
//! an intent: a goal x* among the scene's candidates and a stable linear
//! dynamical system ẋ = A(x − x*) that says how to get there. The filter keeps
//! particles θ = (ϑ₁, ϑ₂, r, goal) and commits to the most probable goal.
//!
//! Pure and deterministic: no IPC, files or clocks; all randomness comes from
//! one seeded generator.

pub mod evidence;
mod fastmath;
pub mod filter;
pub mod frames;
mod kernels;
pub mod likelihood;
mod normals;
pub mod params;
pub mod particles;
pub mod question;
pub mod scene;
pub mod shape;
#[cfg(feature = "msgs")]
pub mod wire;

pub use evidence::{
    DirectionalHint, EvidenceError, HintSource, NamedGoal, PushIncrement, NAME_CONFUSION,
};
pub use filter::{
    fingerprint, Estimate, FilterCheckpoint, FilterError, FilterRng, IntentFilter, StepOutcome,
    StepPhase, TaskShapes,
};
pub use params::{FilterConfig, FilterParams, ParamError, CONFIG_KEYS};
pub use particles::ParticleSet;
pub use question::{Question, QuestionAsker, QuestionPolicy};
pub use scene::{Goal, GoalPrior, Scene, SceneError, SceneFile, MAX_GOALS};
pub use shape::Shape;
