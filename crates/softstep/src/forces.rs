//! Forces: springs, gravity, viscous drag, the user force and the mouse spring — and the particle
//! world as an ODE, `y = [x, v]`, `x' = v`, `v' = a(x, v) = F(x, v) / m + g`.
//!
//! One kernel computes every force. Its `MEASURE` variant also returns, at almost no cost, the
//! energy terms and powers of the state it evaluated (spring potential, damping and drag power,
//! external power, worst stretch): the world calls that variant once per step, at the start state,
//! and the energy audit reads it. The other evaluations (an integrator's later stages) skip it.

use glam::DVec3;

use crate::integrate::{ForceJacobian, JacobianMode, Ode, SecondOrder};
use crate::model::{Model, Spring};

/// The mouse spring: pulls selected particles toward a target point.
#[derive(Clone, Debug, PartialEq)]
pub struct MouseSpring {
    /// Stiffness ks_mouse, N/m: the force on each attached particle is ks_mouse·(target − x).
    /// Default 2.0.
    pub stiffness: f64,
    /// Where the mouse is, m.
    pub target: DVec3,
    /// The attached particles.
    pub particles: Vec<u32>,
}

/// Forces the user applies from outside: a push and the mouse spring. They do work on the system,
/// which the energy audit books as external work.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalForces {
    /// The user force, N, applied to each of `user_particles` (the arrow keys of the classic demo).
    pub user_force: DVec3,
    /// Particles the user force acts on.
    pub user_particles: Vec<u32>,
    /// The mouse spring, when the mouse is dragging.
    pub mouse: Option<MouseSpring>,
}

impl Default for ExternalForces {
    fn default() -> Self {
        ExternalForces { user_force: DVec3::ZERO, user_particles: Vec::new(), mouse: None }
    }
}

/// What the measuring kernel learns about the state it evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceTotals {
    /// Σ ½ ks (|d| − L)², J.
    pub spring_energy: f64,
    /// Power taken out by spring dampers, Σ kd ((dv·d)/|d|)², W (≥ 0).
    pub damping_power: f64,
    /// Power taken out by drag, Σ drag |v|² over free particles, W (≥ 0).
    pub drag_power: f64,
    /// Power put in by the user force and the mouse spring, Σ F·v, W.
    pub external_power: f64,
    /// Largest |d| / L over springs with L > 0 (1 = at rest); 0 with no such spring.
    pub max_stretch: f64,
    /// The spring with that stretch.
    pub max_stretch_spring: u32,
}

/// Computes accelerations `a = F / m + g` (zero for pinned particles) at positions `x` and
/// velocities `v`. With `MEASURE`, also returns the state's [`ForceTotals`].
///
/// No allocation; one pass over particles, one over springs, one over external forces.
pub fn accelerations<const MEASURE: bool>(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    a: &mut [DVec3],
) -> ForceTotals {
    accelerations_with::<MEASURE>(model, ext, x, v, a, None)
}

/// [`accelerations`], with the spring pass split over the workers of `parallel` when given.
pub fn accelerations_with<const MEASURE: bool>(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    a: &mut [DVec3],
    parallel: Option<&mut ParallelForces>,
) -> ForceTotals {
    let n = model.len();
    assert!(x.len() == n && v.len() == n && a.len() == n, "state and model sizes differ");
    let inv_mass = model.inv_mass();
    let env = &model.env;
    let mut totals = ForceTotals::default();

    // Drag on every particle: F = −drag·v (pinned particles have v = 0 and get a = 0 below).
    for (ai, vi) in a.iter_mut().zip(v) {
        *ai = -env.drag * *vi;
    }
    if MEASURE {
        totals.drag_power =
            (0..n).filter(|&i| inv_mass[i] > 0.0).map(|i| env.drag * v[i].length_squared()).sum();
    }

    match parallel {
        Some(p) if p.workers() > 1 => p.spring_forces::<MEASURE>(model.springs(), x, v, a, &mut totals),
        _ => serial_spring_forces::<MEASURE>(model.springs(), 0, x, v, a, &mut totals),
    }

    // The user force and the mouse spring.
    if !ext.user_particles.is_empty() && ext.user_force != DVec3::ZERO {
        for &i in &ext.user_particles {
            let i = i as usize;
            if i < n {
                a[i] += ext.user_force;
                if MEASURE && inv_mass[i] > 0.0 {
                    totals.external_power += ext.user_force.dot(v[i]);
                }
            }
        }
    }
    if let Some(mouse) = &ext.mouse {
        for &i in &mouse.particles {
            let i = i as usize;
            if i < n {
                let f = mouse.stiffness * (mouse.target - x[i]);
                a[i] += f;
                if MEASURE && inv_mass[i] > 0.0 {
                    totals.external_power += f.dot(v[i]);
                }
            }
        }
    }

    // Forces to accelerations; gravity is an acceleration. Pinned particles: inverse mass 0.
    for (ai, &w) in a.iter_mut().zip(inv_mass) {
        *ai = if w > 0.0 { *ai * w + env.gravity } else { DVec3::ZERO };
    }
    totals
}

/// [`spring_forces`] one spring at a time, for wasm and CPUs without AVX: the same operations in
/// the same order (scalar and vector square roots and divisions round alike; the same [`Scatter`]
/// run sums), so the same bits. In wasm lane buffers and software pipelining cost more than they save:
/// jello-10 under RK4 at 10 steps a frame took 5.0–5.2 ms a frame with them in headless
/// Chromium and 4.1–4.3 ms without (native 3.2 ms), measured by scripts/bench-web.sh's loop.
#[inline(always)]
#[cfg_attr(all(target_arch = "x86_64", target_feature = "avx"), allow(dead_code))]
fn spring_forces_scalar<const MEASURE: bool>(
    springs: &[Spring],
    first_index: usize,
    x: &[DVec3],
    v: &[DVec3],
    f: &mut [DVec3],
    totals: &mut ForceTotals,
) {
    let Some(mut pass) = SpringPass::<MEASURE>::new(springs, first_index, f) else { return };
    for (s, sp) in springs.iter().enumerate() {
        // SAFETY: `Model` guarantees every spring's ends are in range (`check_spring`), and `x`
        // and `v` have `model.len()` entries (asserted by `accelerations`).
        let (d, dv) = unsafe { separation(sp, x, v) };
        let len2 = d.length_squared();
        let len = len2.sqrt();
        pass.add(s, sp, d, dv, len, if len2 == 0.0 { 0.0 } else { 1.0 / len });
    }
    pass.finish(totals);
}

/// Adds every spring's force to `f`. The hot loop of the engine (with AVX; elsewhere
/// [`spring_forces_scalar`], the same arithmetic in the same order).
///
/// Two things make it fast, neither changes a bit of the result:
/// - springs go four at a time: their separations stay in registers and their four square roots
///   and four divisions are one AVX instruction each (the divider's throughput bounds a scalar
///   loop); IEEE 754 rounds both exactly, so vector and scalar give the same bits, natively and
///   in wasm;
/// - springs that share their first particle usually come in runs (every preset, and the
///   benchmark lattice, emits a particle's springs together): the force on that particle is
///   summed in a register over the run and stored once ([`Scatter`]), which breaks the
///   store-to-load chain through memory a naive `f[a] -= F` puts on every spring.
///
/// Measured on jello-20 (`make bench`), against the C reference: scalar with a naive scatter
/// 0.77×, run sums 0.83×, 8-lane arrays with software pipelining 0.88×, these register quads 0.95×.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
#[inline(always)]
fn spring_forces<const MEASURE: bool>(
    springs: &[Spring],
    first_index: usize,
    x: &[DVec3],
    v: &[DVec3],
    f: &mut [DVec3],
    totals: &mut ForceTotals,
) {
    use std::arch::x86_64::*;
    let Some(mut pass) = SpringPass::<MEASURE>::new(springs, first_index, f) else { return };
    let mut quads = springs.chunks_exact(4);
    for (p, q) in quads.by_ref().enumerate() {
        // SAFETY: `Model` guarantees every spring's ends are in range (`check_spring`), and `x`
        // and `v` have `model.len()` entries (asserted by `accelerations`).
        let [(d0, dv0), (d1, dv1), (d2, dv2), (d3, dv3)] = unsafe {
            [
                separation(&q[0], x, v),
                separation(&q[1], x, v),
                separation(&q[2], x, v),
                separation(&q[3], x, v),
            ]
        };
        let l = [d0.length_squared(), d1.length_squared(), d2.length_squared(), d3.length_squared()];
        // SAFETY: AVX is enabled at compile time (this function's cfg).
        let (len, inv) = unsafe {
            let r = _mm256_sqrt_pd(_mm256_set_pd(l[3], l[2], l[1], l[0]));
            let i = _mm256_div_pd(_mm256_set1_pd(1.0), r);
            let mut len = [0.0; 4];
            let mut inv = [0.0; 4];
            _mm256_storeu_pd(len.as_mut_ptr(), r);
            _mm256_storeu_pd(inv.as_mut_ptr(), i);
            (len, inv)
        };
        let iv = |k: usize| if l[k] > 0.0 { inv[k] } else { 0.0 };
        pass.add(4 * p, &q[0], d0, dv0, len[0], iv(0));
        pass.add(4 * p + 1, &q[1], d1, dv1, len[1], iv(1));
        pass.add(4 * p + 2, &q[2], d2, dv2, len[2], iv(2));
        pass.add(4 * p + 3, &q[3], d3, dv3, len[3], iv(3));
    }
    let base = springs.len() - quads.remainder().len();
    for (r, sp) in quads.remainder().iter().enumerate() {
        // SAFETY: as above.
        let (d, dv) = unsafe { separation(sp, x, v) };
        let len2 = d.length_squared();
        let len = len2.sqrt();
        pass.add(base + r, sp, d, dv, len, if len2 > 0.0 { 1.0 / len } else { 0.0 });
    }
    pass.finish(totals);
}

/// `(x_a − x_b, v_a − v_b)` of a spring.
///
/// # Safety
/// `sp.a` and `sp.b` must be in range for `x` and `v`.
#[inline(always)]
unsafe fn separation(sp: &Spring, x: &[DVec3], v: &[DVec3]) -> (DVec3, DVec3) {
    let (a, b) = (sp.a as usize, sp.b as usize);
    debug_assert!(a < x.len() && b < x.len() && a != b);
    (*x.get_unchecked(a) - *x.get_unchecked(b), *v.get_unchecked(a) - *v.get_unchecked(b))
}

/// One pass of the spring kernels: the force law, the scatter, and (with `MEASURE`) the energy,
/// damping power and worst stretch, shared by the vector and the scalar loop so both do the same
/// operations in the same order.
struct SpringPass<const MEASURE: bool> {
    scatter: Scatter,
    first_index: usize,
    energy: f64,
    damping_power: f64,
    max_stretch: f64,
    max_spring: u32,
}

impl<const MEASURE: bool> SpringPass<MEASURE> {
    fn new(springs: &[Spring], first_index: usize, f: &mut [DVec3]) -> Option<Self> {
        let first = springs.first()?;
        Some(SpringPass {
            scatter: Scatter { f: f.as_mut_ptr(), run_a: first.a as usize, run_force: DVec3::ZERO },
            first_index,
            energy: 0.0,
            damping_power: 0.0,
            max_stretch: 0.0,
            max_spring: 0,
        })
    }

    /// Spring `s` of the pass with separation `d`, relative velocity `dv`, length `len` and
    /// `inv_len = 1/len` (0 when the ends coincide).
    #[inline(always)]
    fn add(&mut self, s: usize, sp: &Spring, d: DVec3, dv: DVec3, len: f64, inv_len: f64) {
        let stretch = len - sp.rest_length;
        let rate = dv.dot(d) * inv_len; // d|d|/dt
        let force = d * ((sp.stiffness * stretch + sp.damping * rate) * inv_len); // on b
                                                                                  // SAFETY: the spring's ends are in range for `f` (the same invariant as `separation`).
        unsafe { self.scatter.add(sp, force) };
        if MEASURE {
            self.energy += 0.5 * sp.stiffness * stretch * stretch;
            self.damping_power += sp.damping * rate * rate;
            // Compare by multiplication; divide only for a new maximum.
            if sp.rest_length > 0.0 && len > self.max_stretch * sp.rest_length {
                self.max_stretch = len / sp.rest_length;
                self.max_spring = (self.first_index + s) as u32;
            }
        }
    }

    /// Stores the last run's force and adds the measurements into `totals`.
    fn finish(mut self, totals: &mut ForceTotals) {
        self.scatter.flush();
        if MEASURE {
            totals.spring_energy += self.energy;
            totals.damping_power += self.damping_power;
            if self.max_stretch > totals.max_stretch {
                totals.max_stretch = self.max_stretch;
                totals.max_stretch_spring = self.max_spring;
            }
        }
    }
}

/// The spring pass on the calling thread: four at a time with AVX, one at a time elsewhere.
#[inline(always)]
fn serial_spring_forces<const MEASURE: bool>(
    springs: &[Spring],
    first_index: usize,
    x: &[DVec3],
    v: &[DVec3],
    f: &mut [DVec3],
    totals: &mut ForceTotals,
) {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    spring_forces::<MEASURE>(springs, first_index, x, v, f, totals);
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    spring_forces_scalar::<MEASURE>(springs, first_index, x, v, f, totals);
}

/// The spring pass split over a thread pool: the springs are cut into one contiguous range per
/// worker; worker 0 adds into the caller's buffer, the others into buffers of their own, which
/// are then added in worker order. The split and the order are fixed, so a given number of
/// workers always gives the same bits (a different number sums in a different order).
#[cfg(feature = "parallel")]
pub struct ParallelForces {
    pool: rayon::ThreadPool,
    partial: Vec<Vec<DVec3>>,
}

/// Without the `parallel` feature, a stand-in that always has one worker.
#[cfg(not(feature = "parallel"))]
pub struct ParallelForces {
    _private: (),
}

#[cfg(not(feature = "parallel"))]
impl ParallelForces {
    /// Always an error: this build has no thread pool.
    pub fn new(workers: usize) -> Result<Self, String> {
        Err(format!("{workers} workers asked for, but softstep was built without the `parallel` feature"))
    }

    /// Always 1.
    pub fn workers(&self) -> usize {
        1
    }

    fn spring_forces<const MEASURE: bool>(
        &mut self,
        springs: &[Spring],
        x: &[DVec3],
        v: &[DVec3],
        f: &mut [DVec3],
        totals: &mut ForceTotals,
    ) {
        serial_spring_forces::<MEASURE>(springs, 0, x, v, f, totals)
    }
}

#[cfg(feature = "parallel")]
impl ParallelForces {
    /// A pool of `workers` threads (≥ 1).
    pub fn new(workers: usize) -> Result<Self, String> {
        if !(1..=64).contains(&workers) {
            return Err(format!("{workers} workers: between 1 and 64 are supported"));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers)
            .build()
            .map_err(|e| format!("cannot start {workers} threads: {e}"))?;
        Ok(ParallelForces { pool, partial: vec![Vec::new(); workers - 1] })
    }

    /// Number of workers.
    pub fn workers(&self) -> usize {
        self.partial.len() + 1
    }

    fn spring_forces<const MEASURE: bool>(
        &mut self,
        springs: &[Spring],
        x: &[DVec3],
        v: &[DVec3],
        f: &mut [DVec3],
        totals: &mut ForceTotals,
    ) {
        use rayon::prelude::*;
        let workers = self.workers();
        let chunk = springs.len().div_ceil(workers).max(1);
        for p in &mut self.partial {
            p.resize(f.len(), DVec3::ZERO); // allocates only when the model grew
        }
        let partial = &mut self.partial;
        let mut sums = [ForceTotals::default(); 64];
        let sums = &mut sums[..workers.min(64)];
        self.pool.install(|| {
            let (own, rest) = sums.split_first_mut().expect("one worker at least");
            rayon::join(
                || serial_spring_forces::<MEASURE>(&springs[..chunk.min(springs.len())], 0, x, v, f, own),
                || {
                    partial.par_iter_mut().zip(rest.par_iter_mut()).enumerate().for_each(|(k, (buf, t))| {
                        buf.fill(DVec3::ZERO);
                        let start = ((k + 1) * chunk).min(springs.len());
                        let end = ((k + 2) * chunk).min(springs.len());
                        serial_spring_forces::<MEASURE>(&springs[start..end], start, x, v, buf, t);
                    })
                },
            )
        });
        for buf in partial.iter() {
            for (fi, pi) in f.iter_mut().zip(buf) {
                *fi += *pi;
            }
        }
        if MEASURE {
            for t in sums.iter() {
                totals.spring_energy += t.spring_energy;
                totals.damping_power += t.damping_power;
                if t.max_stretch > totals.max_stretch {
                    totals.max_stretch = t.max_stretch;
                    totals.max_stretch_spring = t.max_stretch_spring;
                }
            }
        }
    }
}

/// Adds spring forces into `f`, keeping the running sum for the current first particle.
struct Scatter {
    f: *mut DVec3,
    run_a: usize,
    /// Σ of the forces on `run_a` not yet stored.
    run_force: DVec3,
}

impl Scatter {
    /// Adds `force` to `sp.b` and `−force` to `sp.a`.
    ///
    /// # Safety
    /// `sp.a` and `sp.b` must be in range for `f`.
    #[inline(always)]
    unsafe fn add(&mut self, sp: &Spring, force: DVec3) {
        let a = sp.a as usize;
        if a != self.run_a {
            *self.f.add(self.run_a) += self.run_force;
            self.run_force = DVec3::ZERO;
            self.run_a = a;
        }
        self.run_force -= force;
        // `b != a`, so this store never aliases the pending run sum.
        *self.f.add(sp.b as usize) += force;
    }

    fn flush(&mut self) {
        // SAFETY: `run_a` is a spring end, in range.
        unsafe { *self.f.add(self.run_a) += self.run_force };
        self.run_force = DVec3::ZERO;
    }
}

/// The particle world seen as an ODE: the integrators' right-hand side. Counts its evaluations.
pub struct ParticleSystem<'a> {
    /// Masses, springs, constants.
    pub model: &'a Model,
    /// User and mouse forces.
    pub external: &'a ExternalForces,
    /// Right-hand-side (force) evaluations made through this system.
    pub evaluations: u64,
    /// Worker threads for the spring pass, if any.
    pub parallel: Option<&'a mut ParallelForces>,
    /// (α, β) of the last [`ForceJacobian::prepare`].
    prepared: (f64, f64),
}

impl<'a> ParticleSystem<'a> {
    /// Wraps a model and its external forces.
    pub fn new(model: &'a Model, external: &'a ExternalForces) -> Self {
        ParticleSystem { model, external, evaluations: 0, parallel: None, prepared: (0.0, 0.0) }
    }
}

impl SecondOrder for ParticleSystem<'_> {
    fn accel(&mut self, _t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        self.evaluations += 1;
        accelerations_with::<false>(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            bytemuck::cast_slice_mut(a),
            self.parallel.as_deref_mut(),
        );
    }

    fn jacobian(&mut self) -> Option<&mut dyn ForceJacobian> {
        Some(self)
    }
}

impl ForceJacobian for ParticleSystem<'_> {
    fn inverse_mass(&self, w: &mut [f64]) {
        for (wi, &m) in w.chunks_exact_mut(3).zip(self.model.inv_mass()) {
            wi.fill(m);
        }
    }

    fn apply(
        &mut self,
        _t: f64,
        x: &[f64],
        v: &[f64],
        u: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        out: &mut [f64],
    ) {
        crate::jacobian::apply(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            bytemuck::cast_slice(u),
            alpha,
            beta,
            mode,
            bytemuck::cast_slice_mut(out),
        );
    }

    fn prepare(
        &mut self,
        _t: f64,
        x: &[f64],
        _v: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        cache: &mut Vec<f64>,
    ) -> bool {
        self.prepared = (alpha, beta);
        crate::jacobian::prepare(self.model, bytemuck::cast_slice(x), alpha, beta, mode, cache)
    }

    fn apply_prepared(&mut self, cache: &[f64], u: &[f64], out: &mut [f64]) {
        let (alpha, beta) = self.prepared;
        crate::jacobian::apply_prepared(
            self.model,
            self.external,
            alpha,
            beta,
            cache,
            bytemuck::cast_slice(u),
            bytemuck::cast_slice_mut(out),
        );
    }

    fn diagonal(
        &mut self,
        _t: f64,
        x: &[f64],
        v: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        out: &mut [f64],
    ) {
        crate::jacobian::diagonal(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            alpha,
            beta,
            mode,
            bytemuck::cast_slice_mut(out),
        );
    }
}

impl Ode for ParticleSystem<'_> {
    fn dim(&self) -> usize {
        6 * self.model.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let half = y.len() / 2;
        let (x, v) = y.split_at(half);
        let (dx, dv) = dydt.split_at_mut(half);
        dx.copy_from_slice(v);
        self.accel(t, x, v, dv);
    }

    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        Some(self)
    }
}
