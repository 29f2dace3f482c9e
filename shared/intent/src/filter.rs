//! The intent filter: evidence steps, commitment and the confidence ς.

use crate::evidence::{DirectionalHint, EvidenceError, NamedGoal, PushIncrement};
use crate::frames::{bearing_right, command_bearing, wrap_pi};
use crate::kernels::{self, PushSample, MIN_SPEED};
use crate::likelihood::named_goal_log_likelihood;
use crate::params::FilterParams;
use crate::particles::ParticleSet;
use crate::scene::Scene;
use crate::shape::Shape;
use nalgebra::Matrix2;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thiserror::Error;

/// The generator every random draw of the filter comes from.
pub type FilterRng = Xoshiro256PlusPlus;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum FilterError {
    #[error("checkpoint was made for another scene or other parameters")]
    CheckpointMismatch,
    #[error("checkpoint format {found}, this build reads {expected}")]
    CheckpointFormat { found: u32, expected: u32 },
    #[error("checkpoint is inconsistent: {0}")]
    CheckpointCorrupt(String),
    #[error("{particles} particles cannot keep the floor of {floor} on each of {goals} goals")]
    TooFewParticles {
        particles: usize,
        floor: usize,
        goals: usize,
    },
}

/// One intent: a goal and the shape of the motion towards it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    pub goal: usize,
    pub shape: Shape,
}

impl Estimate {
    pub fn matrix(&self) -> Matrix2<f64> {
        self.shape.matrix()
    }
}

/// The phases of an evidence step, in the order they run; `push_phased` and
/// `direction_phased` name each as it ends (a directional step has no
/// `Matrices` or `Agreement`).
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepPhase {
    /// The random walk of the shapes (and its normal draws).
    ProcessModel,
    /// A rebuilt from the shapes.
    Matrices,
    /// The evidence's log-likelihood of every particle.
    Likelihood,
    /// Normalised weights, the goal posterior and the argmax.
    Weights,
    /// Systematic resampling and the floor.
    Resampling,
    /// ς at the estimate the step left.
    Agreement,
}

/// What one evidence step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    pub step: u64,
    /// This step moved the committed estimate (end of a push, or a hint).
    pub committed: bool,
}

/// The samples of the current push so far: ς is their mean cosine at the
/// estimate after each step, and that estimate moves from step to step, so
/// a running sum would not do.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct PushProgress {
    active: bool,
    /// Each sample as (x, y, vx, vy).
    samples: Vec<[f64; 4]>,
}

#[derive(Debug, Clone)]
pub struct IntentFilter {
    params: FilterParams,
    scene: Scene,
    particles: ParticleSet,
    rng: FilterRng,
    /// ς: 1 until the first push (shapes frozen), then the latest push step's
    /// agreement with the estimate that step left.
    varsigma: f64,
    push: PushProgress,
    step: u64,
    /// Commitments made on evidence (ends of pushes and hints).
    commitments: u64,
    committed: Estimate,
    provisional: Estimate,
    posterior: Vec<f64>,
    // Per-step scratch, sized once.
    log_w: Vec<f64>,
    weights: Vec<f64>,
    samples: Vec<PushSample>,
}

/// Equal belief: the same particles, generator, ς, push progress and estimates
/// (scratch buffers are not state).
impl PartialEq for IntentFilter {
    fn eq(&self, o: &Self) -> bool {
        self.params == o.params
            && self.scene == o.scene
            && self.particles == o.particles
            && self.rng == o.rng
            && self.varsigma == o.varsigma
            && self.push == o.push
            && self.step == o.step
            && self.commitments == o.commitments
            && self.committed == o.committed
            && self.provisional == o.provisional
            && self.posterior == o.posterior
    }
}

impl IntentFilter {
    pub fn new(scene: Scene, params: FilterParams, seed: u64) -> Result<Self, FilterError> {
        let k = scene.len();
        if params.particles < k * params.floor_m || params.particles < k {
            return Err(FilterError::TooFewParticles {
                particles: params.particles,
                floor: params.floor_m,
                goals: k,
            });
        }
        let mut rng = FilterRng::seed_from_u64(seed);
        let particles = ParticleSet::from_prior(&scene, &params, &mut rng);
        let n = params.particles;
        let push_capacity = window_capacity(&params);
        let mut f = Self {
            params,
            particles,
            rng,
            varsigma: 1.0,
            push: PushProgress {
                active: false,
                samples: Vec::with_capacity(push_capacity),
            },
            step: 0,
            commitments: 0,
            committed: Estimate {
                goal: 0,
                shape: Shape {
                    theta1: 0.0,
                    theta2: std::f64::consts::FRAC_PI_2,
                    r: 1.0,
                },
            },
            provisional: Estimate {
                goal: 0,
                shape: Shape {
                    theta1: 0.0,
                    theta2: std::f64::consts::FRAC_PI_2,
                    r: 1.0,
                },
            },
            posterior: vec![0.0; k],
            log_w: vec![0.0; n],
            weights: vec![0.0; n],
            samples: Vec::with_capacity(256),
            scene,
        };
        // Before any evidence the belief is the prior: uniform weights.
        f.weigh_and_estimate(0.0);
        f.committed = f.provisional;
        Ok(f)
    }

    /// Everything needed to continue exactly where this filter is: particles,
    /// generator state, ς, push progress, step count and estimates.
    pub fn checkpoint(&self) -> FilterCheckpoint {
        let (theta1, theta2, r, goal) = self.particles.fields();
        FilterCheckpoint {
            format: FilterCheckpoint::FORMAT,
            fingerprint: fingerprint(&self.scene, &self.params),
            theta1: theta1.to_vec(),
            theta2: theta2.to_vec(),
            r: r.to_vec(),
            goal: goal.to_vec(),
            rng: self.rng.clone(),
            varsigma: self.varsigma,
            push: self.push.clone(),
            step: self.step,
            commitments: self.commitments,
            committed: self.committed,
            provisional: self.provisional,
            posterior: self.posterior.clone(),
        }
    }

    /// Continue from a checkpoint made with the same scene and parameters.
    pub fn restore(
        scene: Scene,
        params: FilterParams,
        c: FilterCheckpoint,
    ) -> Result<Self, FilterError> {
        if c.format != FilterCheckpoint::FORMAT {
            return Err(FilterError::CheckpointFormat {
                found: c.format,
                expected: FilterCheckpoint::FORMAT,
            });
        }
        if c.fingerprint != fingerprint(&scene, &params) {
            return Err(FilterError::CheckpointMismatch);
        }
        let k = scene.len();
        let estimates_ok = [c.committed, c.provisional].iter().all(|e| e.goal < k)
            && c.posterior.len() == k
            && (0.0..=1.0).contains(&c.varsigma);
        if !estimates_ok {
            return Err(FilterError::CheckpointCorrupt(
                "estimates out of range".into(),
            ));
        }
        if !c.push.samples.iter().flatten().all(|v| v.is_finite()) {
            return Err(FilterError::CheckpointCorrupt(
                "a push sample is not finite".into(),
            ));
        }
        let mut push = c.push;
        push.samples
            .reserve(window_capacity(&params).saturating_sub(push.samples.len()));
        let mut rng = c.rng;
        let particles = ParticleSet::restore(&mut rng, k, c.theta1, c.theta2, c.r, c.goal, &params)
            .map_err(FilterError::CheckpointCorrupt)?;
        let n = params.particles;
        Ok(Self {
            params,
            scene,
            particles,
            rng,
            varsigma: c.varsigma,
            push,
            step: c.step,
            commitments: c.commitments,
            committed: c.committed,
            provisional: c.provisional,
            posterior: c.posterior,
            log_w: vec![0.0; n],
            weights: vec![0.0; n],
            samples: Vec::with_capacity(256),
        })
    }

    /// Split each step's particle loops over `threads` parts run on rayon's
    /// pool (1, the default: this thread only). Step inside the pool
    /// (`ThreadPool::install`), so the stepping thread works too instead of
    /// waiting for the pool. The same bits for any count; without the
    /// `parallel` feature every count runs on this thread.
    pub fn set_threads(&mut self, threads: usize) {
        self.particles.set_threads(threads);
    }

    pub fn params(&self) -> &FilterParams {
        &self.params
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn particles(&self) -> &ParticleSet {
        &self.particles
    }

    /// Evidence steps taken so far.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Commitments made on evidence so far; 0 means the committed estimate
    /// is still the prior's (the robot should hold still).
    pub fn commitments(&self) -> u64 {
        self.commitments
    }

    pub fn varsigma(&self) -> f64 {
        self.varsigma
    }

    pub fn committed(&self) -> &Estimate {
        &self.committed
    }

    /// The argmax of the latest step, committed or not.
    pub fn provisional(&self) -> &Estimate {
        &self.provisional
    }

    /// P(goal) after the latest step's likelihood, before resampling.
    pub fn posterior(&self) -> &[f64] {
        &self.posterior
    }

    pub fn push_active(&self) -> bool {
        self.push.active
    }

    /// One increment of a push (the mocap samples since the previous step).
    pub fn push(&mut self, inc: &PushIncrement) -> Result<StepOutcome, EvidenceError> {
        self.push_phased(inc, &mut |_| {})
    }

    /// `push`, calling `mark` as each phase of the step ends (for the bench's
    /// per-phase clock: the filter itself reads no clock).
    #[doc(hidden)]
    pub fn push_phased(
        &mut self,
        inc: &PushIncrement,
        mark: &mut dyn FnMut(StepPhase),
    ) -> Result<StepOutcome, EvidenceError> {
        inc.validate()?;
        if !self.push.active {
            self.push.active = true;
            self.push.samples.clear();
        }
        self.samples.clear();
        self.samples
            .extend(inc.positions.iter().zip(inc.velocities).map(|(x, v)| {
                let speed = v.norm();
                PushSample {
                    x: x.x,
                    y: x.y,
                    vx: v.x,
                    vy: v.y,
                    inv_speed: if speed >= MIN_SPEED { 1.0 / speed } else { 0.0 },
                }
            }));
        self.diffuse();
        mark(StepPhase::ProcessModel);
        self.particles.update_matrices();
        mark(StepPhase::Matrices);
        let scale = self.params.kappa_p / self.params.window_samples;
        let mut goals = [[0.0; 2]; crate::scene::MAX_GOALS];
        for (goal, slot) in goals.iter_mut().enumerate().take(self.scene.len()) {
            let g = self.scene.position(goal);
            *slot = [g.x, g.y];
        }
        let max = self.particles.push_log_likelihood(
            &goals[..self.scene.len()],
            &self.samples,
            scale,
            &mut self.log_w,
        );
        mark(StepPhase::Likelihood);

        self.push
            .samples
            .extend(self.samples.iter().map(|s| [s.x, s.y, s.vx, s.vy]));
        let last = inc.last;
        let outcome = self.finish_step(last, Some(max), mark);
        self.varsigma = self.push_agreement();
        mark(StepPhase::Agreement);
        if last {
            self.push.active = false;
        }
        Ok(outcome)
    }

    /// Ends a push whose last increment will never come (its detector died
    /// mid-push and the successor does not know it): commits on the samples
    /// that arrived, with no new evidence. `None` when no push is under way.
    pub fn abandon_push(&mut self) -> Option<StepOutcome> {
        if !self.push.active {
            return None;
        }
        self.log_w.fill(0.0);
        let outcome = self.finish_step(true, None, &mut |_| {});
        self.varsigma = self.push_agreement();
        self.push.active = false;
        Some(outcome)
    }

    /// ς_k (the paper's definition): the mean cosine between observed and
    /// predicted velocity over every sample of the push so far, the
    /// prediction made by the estimate θ*_k this step left (the provisional
    /// argmax goal and its best particle, which the last increment commits),
    /// floored at zero.
    fn push_agreement(&self) -> f64 {
        let n = self.push.samples.len();
        if n == 0 {
            return self.varsigma;
        }
        let g = self.scene.position(self.provisional.goal);
        let a = self.provisional.shape.matrix();
        let a = [a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]];
        let cos_sum = kernels::push_cosine_at(a, [g.x, g.y], &self.push.samples);
        (cos_sum / n as f64).max(0.0)
    }

    /// A directional hint (voice or gesture); commits at its own step.
    pub fn direction(&mut self, hint: &DirectionalHint) -> Result<StepOutcome, EvidenceError> {
        self.direction_phased(hint, &mut |_| {})
    }

    /// `direction`, calling `mark` as each phase of the step ends.
    #[doc(hidden)]
    pub fn direction_phased(
        &mut self,
        hint: &DirectionalHint,
        mark: &mut dyn FnMut(StepPhase),
    ) -> Result<StepOutcome, EvidenceError> {
        hint.validate()?;
        self.diffuse();
        mark(StepPhase::ProcessModel);
        let alpha_cmd = command_bearing(hint.direction);
        let ln_kappa = self.params.kappa_d.ln();
        let two_var = 2.0 * self.params.sigma_d * self.params.sigma_d;
        for goal in 0..self.scene.len() {
            let alpha = bearing_right(hint.position, hint.heading, self.scene.position(goal));
            let d = wrap_pi(alpha_cmd - alpha);
            let gamma = (-d * d / two_var).exp().max(self.params.eps_d);
            self.log_w[self.particles.group(goal)].fill(gamma * ln_kappa);
        }
        mark(StepPhase::Likelihood);
        Ok(self.finish_step(true, None, mark))
    }

    /// A goal named (an answer to a question); commits at its own step.
    /// Every particle on the named goal gains ln(1 − c), every other one
    /// ln(c / (K − 1)).
    pub fn named_goal(&mut self, named: &NamedGoal) -> Result<StepOutcome, EvidenceError> {
        let k = self.scene.len();
        named.validate(k)?;
        self.diffuse();
        for goal in 0..k {
            let l = named_goal_log_likelihood(goal, named.goal, k, named.confusion);
            self.log_w[self.particles.group(goal)].fill(l);
        }
        Ok(self.finish_step(true, None, &mut |_| {}))
    }

    fn diffuse(&mut self) {
        let k = 1.0 - self.varsigma;
        let (st, sr) = (k * self.params.sigma_theta, k * self.params.sigma_r);
        self.particles.diffuse(&mut self.rng, st, sr, &self.params);
    }

    /// Weights from `log_w` (whose maximum the caller may know), posterior,
    /// commitment, resampling.
    fn finish_step(
        &mut self,
        commit: bool,
        max: Option<f64>,
        mark: &mut dyn FnMut(StepPhase),
    ) -> StepOutcome {
        let max = max.unwrap_or_else(|| self.particles.max_log_weight(&self.log_w));
        let total = self.weigh_and_estimate(max);
        if commit {
            self.committed = self.provisional;
            self.commitments += 1;
        }
        mark(StepPhase::Weights);
        self.particles
            .resample(&mut self.rng, &self.weights, total, &self.params);
        mark(StepPhase::Resampling);
        self.step += 1;
        StepOutcome {
            step: self.step,
            committed: commit,
        }
    }

    /// Normalised weights into `posterior` and the argmax into `provisional`
    /// (`max` is the largest log-weight); returns the unnormalised weight total.
    fn weigh_and_estimate(&mut self, max: f64) -> f64 {
        self.particles
            .exp_weights(&self.log_w, max, &mut self.weights, &mut self.posterior);
        let total: f64 = self.posterior.iter().sum();
        let mut best_goal = 0;
        for goal in 0..self.scene.len() {
            self.posterior[goal] /= total;
            if self.posterior[goal] > self.posterior[best_goal] {
                best_goal = goal;
            }
        }
        let range = self.particles.group(best_goal);
        let best = self.particles.first_argmax(&self.log_w, range);
        self.provisional = Estimate {
            goal: best_goal,
            shape: self.particles.shape(best),
        };
        total
    }
}

/// Room for one push window's samples (τ·f_m), so a push allocates nothing.
fn window_capacity(p: &FilterParams) -> usize {
    p.window_samples.ceil().max(1.0) as usize
}

mod checkpoint;
mod task;

pub use checkpoint::{fingerprint, FilterCheckpoint};
pub use task::TaskShapes;

#[cfg(test)]
mod tests;
