//! Step settings and the step-size control shared by the adaptive methods: [`StepControl`], the
//! scaled error norm, Hairer's initial-step estimate and the PI (proportional–integral) controller.
//!
//! - Error norm (Hairer, Nørsett & Wanner, "Solving Ordinary Differential Equations I", 2nd ed.,
//!   1993, §II.4, eq. 4.11): `err = sqrt(1/n Σ (eᵢ / scᵢ)²)` with
//!   `scᵢ = atol + rtol · max(|y₀ᵢ|, |y₁ᵢ|)`. A step is accepted when `err ≤ 1`.
//! - Initial step (ibid., §II.4 "Automatic selection of the initial step size", p. 169): one extra
//!   evaluation of f.
//! - PI controller (Gustafsson 1991; Hairer & Wanner's DOPRI5 and DOP853 codes): `h_new = h · fac`
//!   with `fac = safety · err^(−(1/(q+1) − w β)) · err_old^β`, safety 0.9, after a rejection no
//!   growth. DOPRI5's form (bogacki-shampine, dormand-prince): w = 0.75, fac in [0.2, 10],
//!   β = 0.04; DOP853's: w = 0.2, fac in [0.333, 6], β = 0. β is a setting
//!   ([`StepControl::pi_beta`]); each method keeps Hairer's as its default.
//! - Stiffness detection (Hairer's test in DOPRI5 and DOP853, ibid. §IV.2 of Vol. II): after an
//!   accepted step, `h·ρ` with `ρ = ‖f(y₁) − f(ŷ)‖ / ‖y₁ − ŷ‖` from two stages at the same time
//!   estimates the step's distance along the stiffest eigenvalue; beyond the method's real-axis
//!   limit 15 times running (reset by 6 steps inside it) the problem "seems to become stiff"
//!   ([`StiffnessMonitor`]). Hairer's codes stop there; softstep reports it and goes on.
//!
//! Every power here is [`pow`], a portable implementation (the `libm` crate, a port of musl's),
//! not the platform's maths library: a step-size decision gives the same bits on every platform,
//! native and wasm alike.

use super::Ode;

/// `x^y`, the same bits on every platform (a step-size decision must not depend on the system's
/// maths library).
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// What an adaptive method does when its error estimate stays above the tolerance at
/// [`StepControl::min_step`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MinStepPolicy {
    /// Stop with [`super::StepError::StepSizeUnderflow`] (the default: no error is accepted
    /// silently).
    #[default]
    Fail,
    /// Accept the smallest step whatever its error, so a run always makes progress.
    Accept,
}

/// How the position-based solvers sweep their constraints ([`StepControl::constraint_solver`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConstraintSolver {
    /// Every constraint in the model's order, each from the positions the previous one left
    /// (the default: the classic sweep, the bits of every scene before this setting existed).
    #[default]
    GaussSeidel,
    /// Every constraint of a sweep from the same positions, the corrections summed per particle
    /// and applied together at the sweep's end, each particle's mass split among its constraints
    /// and over-relaxed by [`StepControl::jacobi_relaxation`] (Macklin et al. 2014, §4.2).
    Jacobi,
    /// Gauss–Seidel colour by colour: the constraints are grouped into colours of which no two
    /// share a particle (computed once when the springs change), so a colour's projections are
    /// independent (and shared among the threads).
    ColouredGaussSeidel,
}

impl ConstraintSolver {
    /// Every choice, in the order `--help` lists them.
    pub const ALL: [ConstraintSolver; 3] =
        [ConstraintSolver::GaussSeidel, ConstraintSolver::Jacobi, ConstraintSolver::ColouredGaussSeidel];

    /// The name scene files and the command line use (`gauss-seidel`, `jacobi`,
    /// `coloured-gauss-seidel`).
    pub fn name(self) -> &'static str {
        match self {
            ConstraintSolver::GaussSeidel => "gauss-seidel",
            ConstraintSolver::Jacobi => "jacobi",
            ConstraintSolver::ColouredGaussSeidel => "coloured-gauss-seidel",
        }
    }
}

/// Every step setting, in one place: the driver ([`super::Solver`]) and the world read only this.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StepControl {
    /// Largest step, s: the step a driver offers — the one fixed-step methods take, the cap of
    /// adaptive ones; the particle world's step (`World::step_once`, `advance`; `World::run`,
    /// `run_steps` and `step` take theirs as an argument). Default 0.01 (the classic demo's);
    /// `f64::INFINITY` lets an adaptive method choose freely in [`super::Solver`].
    pub max_step: f64,
    /// Smallest step an adaptive method takes, s. Default 1e-9.
    pub min_step: f64,
    /// What happens when the error stays too large at `min_step`. Default [`MinStepPolicy::Fail`].
    pub at_min_step: MinStepPolicy,
    /// Relative tolerance on each component of y. Default 1e-4.
    pub rtol: f64,
    /// Absolute tolerance on each component of y (m, m/s for particles). Default 1e-7.
    pub atol: f64,
    /// Error control of the adaptive methods. `false`: they take exactly the step offered and
    /// accept it whatever its error estimate (for convergence studies of the underlying formula).
    /// Default true.
    pub error_control: bool,
    /// Most steps one run may take: accepted steps of one [`super::Solver::integrate`] call
    /// (of each interval of [`super::Solver::solve_at`]), world steps of one [`crate::World::run`]
    /// or [`crate::World::run_steps`] — and, there, the integrator steps an adaptive method takes
    /// inside them — (not [`crate::World::advance`], which has its frame budget). A world run
    /// that needs more world steps is refused before its first. Default 10⁹.
    pub max_steps: u64,
    /// Newton iterations of the implicit methods (0: the method's default; 1: one linearised step,
    /// Baraff–Witkin). Default 0.
    pub newton_iterations: u32,
    /// Relative residual at which conjugate gradients stop. Default 1e-6.
    pub linear_tolerance: f64,
    /// Most conjugate-gradient iterations per linear solve; a solve that does not reach
    /// `linear_tolerance` by then fails the step ([`super::StepError::SolverFailed`]). Default 1000.
    pub linear_max_iterations: u32,
    /// Substeps of each step for the position-based solvers (`xpbd`, `pbd`, `soft-step`): the step is split into this
    /// many equal substeps, each a prediction and a constraint projection. Default 10.
    pub substeps: u32,
    /// Constraint-projection sweeps (Gauss–Seidel over every constraint) per substep of the
    /// position-based solvers (soft-step: its solve sweeps, before the relax pass). Default 1 (Macklin et al. 2019, "Small Steps": substeps, not
    /// iterations, buy accuracy).
    pub constraint_iterations: u32,
    /// How `xpbd` sweeps its constraints: in order ([`ConstraintSolver::GaussSeidel`], the
    /// default), all from the same positions ([`ConstraintSolver::Jacobi`]) or colour by colour
    /// ([`ConstraintSolver::ColouredGaussSeidel`]). `pbd` and `soft-step` always sweep in order
    /// (they ignore it). Scene files: `"constraint_solver": "jacobi"`.
    #[serde(skip_serializing_if = "is_default_solver")]
    pub constraint_solver: ConstraintSolver,
    /// The over-relaxation ω of [`ConstraintSolver::Jacobi`] (unit-less, 0 < ω < 2). Each
    /// particle's mass is split among the n springs that touch it (each sees mass m/n) and the
    /// stiff part of every projection is scaled by ω: for rigid springs whose two ends have the
    /// same n this is exactly the averaging of Macklin et al. 2014 (§4.2: a particle takes ω/n
    /// of each correction), but it keeps a spring's compliance its own (averaging the positions
    /// alone would make every spring n/ω times softer at one sweep per substep). Below 2 a sweep
    /// cannot diverge (the split masses bound its largest eigenvalue by 1); 1 is plain averaging.
    /// Default 1.5 (Macklin et al.'s). The other solvers ignore it.
    #[serde(skip_serializing_if = "is_default_relaxation")]
    pub jacobi_relaxation: f64,
    /// β of the embedded pairs' PI step-size controller (unit-less, 0 ≤ β ≤ 0.2: 0 is the
    /// elementary controller; Hairer warns of larger values). Default `None`: each method's own —
    /// 0.04 for bogacki-shampine and dormand-prince (DOPRI5's), 0 for dop853 (DOP853's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pi_beta: Option<f64>,
    /// Local–global iterations per step of `projective-dynamics` (Liu et al. 2013): more bring
    /// it closer to backward Euler solved exactly. Default 10.
    pub projective_iterations: u32,
    /// The projection stiffness `k` of `pbd` (dimensionless, from 0: springs do nothing, to 1:
    /// each projection removes the whole error — rigid rods): the fraction of a spring's length
    /// error removed per projection, the same for every spring (PBD has no material stiffness;
    /// the other methods ignore it). Default 1.
    pub pbd_stiffness: f64,
    /// Whether `soft-step` ends each substep with Box2D's relax pass (one more sweep of the soft
    /// constraints at the substep's new positions). Default true (Box2D's).
    pub soft_step_relax: bool,
    /// The position-based solvers' wall contacts, resolved in every substep: a point that hits a
    /// wall slower than this (m/s, along the wall's normal) stops there instead of bouncing, so a
    /// resting body does not jitter (Box2D's `restitutionThreshold`). Default 1 m/s.
    pub restitution_threshold: f64,
    /// The fastest a position-based solver moves a point that is already past a wall back out,
    /// m/s (Box2D's `maxContactPushSpeed`): a point found deep in a wall (after an edit) comes
    /// out over several substeps instead of being shot out. Default 3 m/s.
    pub contact_push_speed: f64,
}

impl Default for StepControl {
    fn default() -> Self {
        StepControl {
            max_step: 0.01,
            min_step: 1e-9,
            at_min_step: MinStepPolicy::Fail,
            rtol: 1e-4,
            atol: 1e-7,
            error_control: true,
            max_steps: 1_000_000_000,
            newton_iterations: 0,
            linear_tolerance: 1e-6,
            linear_max_iterations: 1000,
            substeps: 10,
            constraint_iterations: 1,
            constraint_solver: ConstraintSolver::GaussSeidel,
            jacobi_relaxation: DEFAULT_JACOBI_RELAXATION,
            pi_beta: None,
            projective_iterations: 10,
            pbd_stiffness: 1.0,
            soft_step_relax: true,
            restitution_threshold: 1.0,
            contact_push_speed: 3.0,
        }
    }
}

/// The default [`StepControl::jacobi_relaxation`] (Macklin et al. 2014's ω = 1.5).
pub const DEFAULT_JACOBI_RELAXATION: f64 = 1.5;

fn is_default_solver(s: &ConstraintSolver) -> bool {
    *s == ConstraintSolver::GaussSeidel
}

fn is_default_relaxation(w: &f64) -> bool {
    w.to_bits() == DEFAULT_JACOBI_RELAXATION.to_bits()
}

/// Largest [`StepControl::pi_beta`] (Hairer's DOPRI5 and DOP853 refuse more as "curious input").
pub const MAX_PI_BETA: f64 = 0.2;

/// Largest [`StepControl::substeps`], [`StepControl::constraint_iterations`] and
/// [`StepControl::projective_iterations`].
pub const MAX_SUBSTEP_SETTING: u32 = 10_000;

/// A step setting that is out of range: which field, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct ControlError {
    /// The field, by its [`StepControl`] name (`max_step`, `rtol`, …).
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

impl StepControl {
    /// Default settings with the given relative and absolute tolerance.
    pub fn tolerances(rtol: f64, atol: f64) -> Self {
        StepControl { rtol, atol, ..StepControl::default() }
    }

    /// Fixed steps of `h` for every method: adaptive ones without error control.
    pub fn fixed(h: f64) -> Self {
        StepControl { max_step: h, error_control: false, ..StepControl::default() }
    }

    /// Checks every field; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |field, problem: String| Err(ControlError { field, problem });
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return bad("max_step", positive_seconds_problem(self.max_step, true));
        }
        check_positive_seconds(self.min_step).or_else(|p| bad("min_step", p))?;
        check_positive(self.rtol).or_else(|p| bad("rtol", p))?;
        check_positive(self.atol).or_else(|p| bad("atol", p))?;
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1".into());
        }
        check_positive(self.linear_tolerance).or_else(|p| bad("linear_tolerance", p))?;
        if self.linear_max_iterations == 0 {
            return bad("linear_max_iterations", "must be at least 1".into());
        }
        if let Some(beta) = self.pi_beta {
            if !(0.0..=MAX_PI_BETA).contains(&beta) {
                return bad("pi_beta", format!("must be a number from 0 to {MAX_PI_BETA}, got {beta}"));
            }
        }
        // Bounded, so one step can never ask for an unbounded amount of work.
        for (field, n) in [
            ("substeps", self.substeps),
            ("constraint_iterations", self.constraint_iterations),
            ("projective_iterations", self.projective_iterations),
        ] {
            if !(1..=MAX_SUBSTEP_SETTING).contains(&n) {
                return bad(
                    field,
                    format!("must be a whole number from 1 to {MAX_SUBSTEP_SETTING}, got {n}"),
                );
            }
        }
        if !(self.jacobi_relaxation > 0.0 && self.jacobi_relaxation < 2.0) {
            let problem = format!(
                "must be a number between 0 and 2, both excluded (2 and beyond can diverge), got {}",
                self.jacobi_relaxation
            );
            return bad("jacobi_relaxation", problem);
        }
        check_fraction(self.pbd_stiffness).or_else(|p| bad("pbd_stiffness", p))?;
        if !(self.restitution_threshold.is_finite() && self.restitution_threshold >= 0.0) {
            let problem = format!("must be a finite speed ≥ 0 m/s, got {}", self.restitution_threshold);
            return bad("restitution_threshold", problem);
        }
        check_positive(self.contact_push_speed).or_else(|p| bad("contact_push_speed", p))?;
        Ok(())
    }
}

/// The engine's one check of a dimensionless fraction (PBD's stiffness): `Ok` for `0 ≤ x ≤ 1`.
pub fn check_fraction(x: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&x) {
        Ok(())
    } else {
        Err(format!("must be a number from 0 to 1 (dimensionless), got {x}"))
    }
}

fn positive_seconds_problem(x: f64, infinite_ok: bool) -> String {
    if infinite_ok {
        format!("must be a positive number of seconds (> 0), got {x}")
    } else {
        format!("must be a finite positive number of seconds (> 0), got {x}")
    }
}

/// The engine's one check of a step length: `Ok` for a finite `x > 0`, else the problem in words
/// (`must be a finite positive number of seconds (> 0), got …`), for callers to prefix with the field.
pub fn check_positive_seconds(x: f64) -> Result<(), String> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(positive_seconds_problem(x, false))
    }
}

/// The engine's one check of a positive quantity (tolerances, scales): `Ok` for a finite `x > 0`.
pub fn check_positive(x: f64) -> Result<(), String> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(format!("must be a finite positive number (> 0), got {x}"))
    }
}

/// The scaled RMS norm of an error estimate `err` between `y0` and `y1`. Non-finite errors give
/// ∞ (reject); finite ones give a finite norm, even when tolerances far below the state's scale
/// make the squares overflow (then the sum is rescaled by its largest term), so a step-size
/// underflow there reports a number, not a state that was never non-finite.
pub fn error_norm(err: &[f64], y0: &[f64], y1: &[f64], tol: &StepControl) -> f64 {
    let n = err.len().max(1) as f64;
    let ratios =
        || err.iter().zip(y0).zip(y1).map(|((&e, &a), &b)| e / (tol.atol + tol.rtol * a.abs().max(b.abs())));
    let s: f64 = ratios().map(|r| r * r).sum();
    let e = (s / n).sqrt();
    if e.is_finite() {
        return e;
    }
    let largest = ratios().fold(0.0, |m: f64, r| m.max(r.abs()));
    if !ratios().all(f64::is_finite) || largest == 0.0 {
        return f64::INFINITY;
    }
    let scaled: f64 = ratios().map(|r| (r / largest) * (r / largest)).sum();
    largest * (scaled / n).sqrt()
}

/// Hairer's starting step for a method of order `order`, at most `h_max`: one evaluation of f.
/// `y1` and `f1` are scratch of the state's length.
#[allow(clippy::too_many_arguments)]
pub fn initial_step(
    sys: &mut dyn Ode,
    t: f64,
    y: &[f64],
    f0: &[f64],
    order: u32,
    h_max: f64,
    tol: &StepControl,
    y1: &mut [f64],
    f1: &mut [f64],
) -> f64 {
    let n = y.len().max(1) as f64;
    let (mut dnf, mut dny) = (0.0, 0.0);
    for (&yi, &fi) in y.iter().zip(f0) {
        let sk = tol.atol + tol.rtol * yi.abs();
        dnf += (fi / sk) * (fi / sk);
        dny += (yi / sk) * (yi / sk);
    }
    let (d0, d1) = ((dny / n).sqrt(), (dnf / n).sqrt());
    let mut h0 = if d0 <= 1e-5 || d1 <= 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    h0 = h0.min(h_max);
    for i in 0..y.len() {
        y1[i] = y[i] + h0 * f0[i];
    }
    sys.rhs(t + h0, y1, f1);
    let mut der2 = 0.0;
    for i in 0..y.len() {
        let sk = tol.atol + tol.rtol * y[i].abs();
        let d = (f1[i] - f0[i]) / sk;
        der2 += d * d;
    }
    let d2 = (der2 / n).sqrt() / h0;
    let der = d1.max(d2);
    let h1 =
        if der <= 1e-15 { (1e-6f64).max(h0 * 1e-3) } else { pow(0.01 / der, 1.0 / (order as f64 + 1.0)) };
    let h = (100.0 * h0).min(h1).min(h_max);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        h_max.min(1e-6)
    }
}

/// Hairer's PI step-size controller (DOPRI5's or DOP853's constants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiController {
    /// Safety factor. 0.9.
    pub safety: f64,
    /// Smallest factor h_new / h. 0.2 (DOPRI5), 0.333 (DOP853).
    pub min_factor: f64,
    /// Largest factor h_new / h. 10 (DOPRI5), 6 (DOP853).
    pub max_factor: f64,
    /// β of the integral part when [`StepControl::pi_beta`] is `None`. 0.04 (DOPRI5), 0 (DOP853).
    pub default_beta: f64,
    /// `1/(q+1)`, q the order of the error estimate.
    expo0: f64,
    /// The weight w of β in the exponent `1/(q+1) − w β`: 0.75 (DOPRI5), 0.2 (DOP853).
    beta_weight: f64,
    /// The previous accepted error (Hairer's `facold`).
    err_old: f64,
    /// Whether the last trial was rejected.
    last_rejected: bool,
}

impl PiController {
    /// DOPRI5's controller for an embedded pair whose lower order is `q`
    /// (`expo1 = 1/(q+1) − 0.75β`, factors 0.2–10, β = 0.04).
    pub fn new(q: u32) -> Self {
        PiController {
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
            default_beta: 0.04,
            expo0: 1.0 / (q as f64 + 1.0),
            beta_weight: 0.75,
            err_old: 1e-4,
            last_rejected: false,
        }
    }

    /// DOP853's controller (`expo1 = 1/8 − 0.2β`, factors 0.333–6, β = 0).
    pub fn dop853() -> Self {
        PiController {
            min_factor: 0.333,
            max_factor: 6.0,
            default_beta: 0.0,
            expo0: 1.0 / 8.0,
            beta_weight: 0.2,
            ..PiController::new(7)
        }
    }

    /// Forgets the error history.
    pub fn reset(&mut self) {
        self.err_old = 1e-4;
        self.last_rejected = false;
    }

    /// Given the error norm of a trial of `h`, whether to accept it and the next step to try;
    /// `beta` is [`StepControl::pi_beta`] (`None`: [`PiController::default_beta`]).
    pub fn decide(&mut self, err: f64, h: f64, beta: Option<f64>) -> (bool, f64) {
        if !err.is_finite() {
            self.last_rejected = true;
            return (false, h * self.min_factor);
        }
        let beta = beta.unwrap_or(self.default_beta);
        let fac11 = pow(err, self.expo0 - self.beta_weight * beta);
        if err <= 1.0 {
            // fac = fac11 / err_old^β / safety, bounded; h_new = h / fac
            let fac = (fac11 / pow(self.err_old, beta) / self.safety)
                .clamp(1.0 / self.max_factor, 1.0 / self.min_factor);
            let mut h_new = h / fac;
            if self.last_rejected {
                h_new = h_new.min(h);
            }
            self.err_old = err.max(1e-4);
            self.last_rejected = false;
            (true, h_new)
        } else {
            let fac = (fac11 / self.safety).min(1.0 / self.min_factor);
            self.last_rejected = true;
            (false, h / fac)
        }
    }
}

/// Stiffness, as Hairer's test in DOPRI5 and DOP853 saw it: where it was first detected.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Stiffness {
    /// The end of the step at which the test fired, s.
    pub t: f64,
    /// h·ρ of that step over the method's real-axis limit (> 1: the step sits outside the
    /// explicit formula's stability interval, so stability, not accuracy, limits the step).
    pub ratio: f64,
}

impl Stiffness {
    /// What to tell a user, the one text of the CLI and the page.
    pub fn advice(&self) -> String {
        format!(
            "this looks stiff (from t = {:.4} s the step sat on the explicit method's stability limit): try radau5 or implicit-euler",
            self.t
        )
    }
}

/// Hairer's count of the stiffness test: 15 accepted steps running beyond the limit detect
/// stiffness; 6 running inside it reset the count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffnessMonitor {
    hits: u32,
    misses: u32,
    /// The first detection, kept.
    pub detected: Option<Stiffness>,
}

impl StiffnessMonitor {
    /// Consecutive steps beyond the limit that detect stiffness (Hairer's 15).
    pub const HITS: u32 = 15;
    /// Consecutive steps inside the limit that reset the count (Hairer's 6).
    pub const RESET: u32 = 6;

    /// Books one accepted step ending at `t` whose test gave `ratio` (`h·ρ / limit`, `None`: not
    /// tested, nothing booked); returns the first detection so far.
    pub fn book(&mut self, t: f64, ratio: Option<f64>) -> Option<Stiffness> {
        if let Some(r) = ratio {
            self.observe(t, r);
        }
        self.detected
    }

    /// Books one accepted step ending at `t` whose `h·ρ / limit` is `ratio`.
    pub fn observe(&mut self, t: f64, ratio: f64) {
        if ratio > 1.0 {
            self.misses = 0;
            self.hits += 1;
            if self.hits >= Self::HITS && self.detected.is_none() {
                self.detected = Some(Stiffness { t, ratio });
            }
        } else {
            self.misses += 1;
            if self.misses >= Self::RESET {
                self.hits = 0;
            }
        }
    }
}

/// The elementary controller of step doubling: `h_new = h · clamp(safety · err^(−1/(p+1)), 0.2, 5)`,
/// no growth right after a rejection.
pub fn elementary_factor(err: f64, order_plus_one: f64) -> f64 {
    if !err.is_finite() {
        return 0.2;
    }
    if err == 0.0 {
        return 5.0;
    }
    (0.9 * pow(err, -1.0 / order_plus_one)).clamp(0.2, 5.0)
}

/// The first trial step of an adaptive method offered `h`: exactly `h` without error control;
/// else its own proposal from the last step or, after a (re)start, `estimate(h)` (Hairer's
/// [`initial_step`]), within `[min(min_step, h), h]`.
pub fn first_trial(
    control: &StepControl,
    proposal: Option<f64>,
    h: f64,
    estimate: impl FnOnce(f64) -> f64,
) -> f64 {
    if !control.error_control {
        return h;
    }
    proposal.unwrap_or_else(|| estimate(h)).min(h).max(control.min_step.min(h))
}

/// What a driver-independent adaptive step does with a trial whose scaled error norm is `err`,
/// given the controller's own verdict `ok`: keep it (`Ok(true)`), retry smaller (`Ok(false)`), or
/// fail with a step-size underflow when `h_try` is already at the smallest step and
/// [`StepControl::at_min_step`] is [`MinStepPolicy::Fail`]. Without error control every trial is
/// kept.
pub fn keep_trial(
    control: &StepControl,
    ok: bool,
    err: f64,
    t: f64,
    h_try: f64,
) -> Result<bool, super::StepError> {
    if ok || !control.error_control {
        return Ok(true);
    }
    if h_try <= control.min_step {
        return match control.at_min_step {
            MinStepPolicy::Accept => Ok(true),
            MinStepPolicy::Fail => Err(super::StepError::StepSizeUnderflow { t, h: h_try, error: err }),
        };
    }
    Ok(false)
}
