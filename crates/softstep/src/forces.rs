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
/// the same order as the vector loop (scalar and vector square roots and divisions round alike; the
/// same [`Scatter`] run sums; the same four measurement lanes), so the same bits. In wasm lane
/// buffers and software pipelining cost more than they save: jello-10 under RK4 at 10 steps a frame
/// took 5.0–5.2 ms a frame with them in headless Chromium and 4.1–4.3 ms without (native 3.2 ms),
/// measured by scripts/bench-web.sh's loop.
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
        unsafe { pass.add(s, sp, x, v) };
    }
    pass.finish(totals);
}

/// Adds every spring's force to `f`. The hot loop of the engine (with AVX; elsewhere
/// [`spring_forces_scalar`], the same arithmetic in the same order, so the same bits).
///
/// Springs go four at a time, all their arithmetic in AVX registers:
/// - each spring's separation `d = x_a − x_b` and `dv = v_a − v_b` is taken as an (x, y) pair and
///   a z, and the four pairs are transposed into lanes `dx, dy, dz` (six shuffles per quad); the
///   spring constants come from one 4×4 transpose of the four 32-byte `Spring`s;
/// - the force law runs once for four springs: one `sqrt`, one division (the divider's throughput
///   bounds a scalar loop; IEEE 754 rounds both exactly, so lanes give the scalar bits), and no
///   fused multiply–adds (they would round differently from wasm);
/// - the forces are transposed back and scattered in spring order: `f_b` as an (x, y) pair and a
///   z, and the force on `a` summed in registers over the run of springs that share their first
///   particle (every preset, and the benchmark lattice, emits a particle's springs together) and
///   stored once, which breaks the store-to-load chain through memory a naive `f[a] -= F` puts
///   on every spring.
///
/// With `MEASURE` the energy, damping power and worst stretch are kept in four lanes (spring `s`
/// of the pass in lane `s mod 4`), which the scalar loop reproduces.
///
/// Measured on jello-20 (`make bench`), against the C reference: scalar with a naive scatter
/// 0.77×, run sums 0.83×, 8-lane arrays with software pipelining 0.88×, quads with only the square
/// roots and divisions in vectors 0.95–0.97×, this loop: see `make bench` and docs/integrators.md.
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
    let xp = x.as_ptr() as *const f64;
    let vp = v.as_ptr() as *const f64;
    let fp = pass.scatter.f as *mut f64;
    let mut quads = springs.chunks_exact(4);
    // SAFETY (whole block): AVX is enabled at compile time (this function's cfg). `Model`
    // guarantees every spring's ends are in range (`check_spring`), `x`, `v` and `f` have
    // `model.len()` entries (asserted by `accelerations`), and `DVec3` is three packed f64, so
    // particle `i`'s coordinates are `p[3i..3i + 3]`; a `Spring` is 32 bytes (`repr(C)`: the
    // indices, then L, ks, kd), read here as four f64 of which the first is not used as a number.
    unsafe {
        let zero = _mm256_setzero_pd();
        let one = _mm256_set1_pd(1.0);
        let half = _mm256_set1_pd(0.5);
        let mut run_a = pass.scatter.run_a;
        let mut run_xy = _mm_setzero_pd();
        let mut run_z = 0.0f64;
        let mut energy = zero;
        let mut damping = zero;
        let mut max_stretch = zero;
        let mut max_spring = zero;
        let mut index = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
        let four = _mm256_set1_pd(4.0);
        for q in quads.by_ref() {
            let ends = [(q[0].a, q[0].b), (q[1].a, q[1].b), (q[2].a, q[2].b), (q[3].a, q[3].b)];
            // Separations, spring by spring: an (x, y) pair and a z.
            let mut dxy = [_mm_setzero_pd(); 4];
            let mut dvxy = [_mm_setzero_pd(); 4];
            let mut dz = [0.0; 4];
            let mut dvz = [0.0; 4];
            for k in 0..4 {
                let (a, b) = (3 * ends[k].0 as usize, 3 * ends[k].1 as usize);
                dxy[k] = _mm_sub_pd(_mm_loadu_pd(xp.add(a)), _mm_loadu_pd(xp.add(b)));
                dvxy[k] = _mm_sub_pd(_mm_loadu_pd(vp.add(a)), _mm_loadu_pd(vp.add(b)));
                dz[k] = *xp.add(a + 2) - *xp.add(b + 2);
                dvz[k] = *vp.add(a + 2) - *vp.add(b + 2);
            }
            // Into lanes: [x0 y0 | x2 y2] and [x1 y1 | x3 y3] unpack to [x0 x1 | x2 x3], [y0 y1 | y2 y3].
            let lo = _mm256_set_m128d(dxy[2], dxy[0]);
            let hi = _mm256_set_m128d(dxy[3], dxy[1]);
            let (dx, dy) = (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi));
            let dz = _mm256_set_pd(dz[3], dz[2], dz[1], dz[0]);
            let lo = _mm256_set_m128d(dvxy[2], dvxy[0]);
            let hi = _mm256_set_m128d(dvxy[3], dvxy[1]);
            let (dvx, dvy) = (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi));
            let dvz = _mm256_set_pd(dvz[3], dvz[2], dvz[1], dvz[0]);
            // The constants: rows [ends, L, ks, kd] of the four springs, transposed.
            let base = q.as_ptr() as *const f64;
            let (s0, s1) = (_mm256_loadu_pd(base), _mm256_loadu_pd(base.add(4)));
            let (s2, s3) = (_mm256_loadu_pd(base.add(8)), _mm256_loadu_pd(base.add(12)));
            let (t0, t1) = (_mm256_unpacklo_pd(s0, s1), _mm256_unpackhi_pd(s0, s1)); // [e e|ks ks], [L L|kd kd]
            let (t2, t3) = (_mm256_unpacklo_pd(s2, s3), _mm256_unpackhi_pd(s2, s3));
            let rest = _mm256_permute2f128_pd(t1, t3, 0x20);
            let kd = _mm256_permute2f128_pd(t1, t3, 0x31);
            let ks = _mm256_permute2f128_pd(t0, t2, 0x31);
            // The force law (the scalar loop's `SpringPass::add`, lane by lane).
            let len2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let len = _mm256_sqrt_pd(len2);
            let inv = _mm256_andnot_pd(_mm256_cmp_pd(len2, zero, _CMP_EQ_OQ), _mm256_div_pd(one, len));
            let stretch = _mm256_sub_pd(len, rest);
            let dot = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dvx, dx), _mm256_mul_pd(dvy, dy)),
                _mm256_mul_pd(dvz, dz),
            );
            let rate = _mm256_mul_pd(dot, inv);
            let m = _mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(ks, stretch), _mm256_mul_pd(kd, rate)), inv);
            let (fx, fy, fz) = (_mm256_mul_pd(dx, m), _mm256_mul_pd(dy, m), _mm256_mul_pd(dz, m));
            if MEASURE {
                let e = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(half, ks), stretch), stretch);
                energy = _mm256_add_pd(energy, e);
                damping = _mm256_add_pd(damping, _mm256_mul_pd(_mm256_mul_pd(kd, rate), rate));
                let longer = _mm256_and_pd(
                    _mm256_cmp_pd(rest, zero, _CMP_GT_OQ),
                    _mm256_cmp_pd(len, _mm256_mul_pd(max_stretch, rest), _CMP_GT_OQ),
                );
                max_stretch = _mm256_blendv_pd(max_stretch, _mm256_div_pd(len, rest), longer);
                max_spring = _mm256_blendv_pd(max_spring, index, longer);
                index = _mm256_add_pd(index, four);
            }
            // Back to springs: (x, y) pairs and z's, scattered in spring order.
            let lo = _mm256_unpacklo_pd(fx, fy); // [x0 y0 | x2 y2]
            let hi = _mm256_unpackhi_pd(fx, fy); // [x1 y1 | x3 y3]
            let fxy = [
                _mm256_castpd256_pd128(lo),
                _mm256_castpd256_pd128(hi),
                _mm256_extractf128_pd(lo, 1),
                _mm256_extractf128_pd(hi, 1),
            ];
            let mut fzs = [0.0; 4];
            _mm256_storeu_pd(fzs.as_mut_ptr(), fz);
            for k in 0..4 {
                let (a, b) = (ends[k].0 as usize, ends[k].1 as usize);
                if a != run_a {
                    let p = fp.add(3 * run_a);
                    _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), run_xy));
                    *p.add(2) += run_z;
                    run_xy = _mm_setzero_pd();
                    run_z = 0.0;
                    run_a = a;
                }
                run_xy = _mm_sub_pd(run_xy, fxy[k]);
                run_z -= fzs[k];
                // `b != a`, so this store never aliases the pending run sum.
                let p = fp.add(3 * b);
                _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), fxy[k]));
                *p.add(2) += fzs[k];
            }
        }
        // Hand the registers back to the scalar pass for the last springs.
        let mut xy = [0.0; 2];
        _mm_storeu_pd(xy.as_mut_ptr(), run_xy);
        pass.scatter.run_a = run_a;
        pass.scatter.run_force = DVec3::new(xy[0], xy[1], run_z);
        if MEASURE {
            let m = &mut pass.measure;
            _mm256_storeu_pd(m.energy.as_mut_ptr(), energy);
            _mm256_storeu_pd(m.damping_power.as_mut_ptr(), damping);
            _mm256_storeu_pd(m.max_stretch.as_mut_ptr(), max_stretch);
            let mut spring = [0.0; 4];
            _mm256_storeu_pd(spring.as_mut_ptr(), max_spring);
            m.max_spring = spring.map(|s| s as usize);
        }
    }
    let base = springs.len() - quads.remainder().len();
    for (r, sp) in quads.remainder().iter().enumerate() {
        // SAFETY: as above.
        unsafe { pass.add(base + r, sp, x, v) };
    }
    pass.finish(totals);
}

/// One pass of the spring kernels: the scatter and (with `MEASURE`) the measurement lanes; the
/// scalar loop also takes its force law from here.
struct SpringPass<const MEASURE: bool> {
    scatter: Scatter,
    first_index: usize,
    measure: Lanes,
}

/// The measurements of a spring pass in four lanes: spring `s` of the pass goes to lane `s mod 4`,
/// so the vector loop keeps them in one register each and the scalar loop gives the same bits.
#[derive(Default)]
struct Lanes {
    /// Σ ½ ks (|d| − L)², J.
    energy: [f64; 4],
    /// Σ kd ((dv·d)/|d|)², W.
    damping_power: [f64; 4],
    /// Largest |d| / L of the lane (a spring replaces the lane's maximum when |d| > max·L).
    max_stretch: [f64; 4],
    /// Index in the pass of the spring with that stretch.
    max_spring: [usize; 4],
}

impl<const MEASURE: bool> SpringPass<MEASURE> {
    fn new(springs: &[Spring], first_index: usize, f: &mut [DVec3]) -> Option<Self> {
        let first = springs.first()?;
        Some(SpringPass {
            scatter: Scatter { f: f.as_mut_ptr(), run_a: first.a as usize, run_force: DVec3::ZERO },
            first_index,
            measure: Lanes::default(),
        })
    }

    /// Spring `s` of the pass: its force law, its scatter and its measurement.
    ///
    /// # Safety
    /// The spring's ends must be in range for `x`, `v` and the pass's `f`.
    #[inline(always)]
    unsafe fn add(&mut self, s: usize, sp: &Spring, x: &[DVec3], v: &[DVec3]) {
        let (a, b) = (sp.a as usize, sp.b as usize);
        debug_assert!(a < x.len() && b < x.len() && a != b);
        let d = *x.get_unchecked(a) - *x.get_unchecked(b);
        let dv = *v.get_unchecked(a) - *v.get_unchecked(b);
        let len2 = d.length_squared();
        let len = len2.sqrt();
        let inv_len = if len2 == 0.0 { 0.0 } else { 1.0 / len };
        let stretch = len - sp.rest_length;
        let rate = dv.dot(d) * inv_len; // d|d|/dt
        let force = d * ((sp.stiffness * stretch + sp.damping * rate) * inv_len); // on b
        self.scatter.add(sp, force);
        if MEASURE {
            let m = &mut self.measure;
            let l = s % 4;
            m.energy[l] += 0.5 * sp.stiffness * stretch * stretch;
            m.damping_power[l] += sp.damping * rate * rate;
            // Compare by multiplication; divide only for a new maximum.
            if sp.rest_length > 0.0 && len > m.max_stretch[l] * sp.rest_length {
                m.max_stretch[l] = len / sp.rest_length;
                m.max_spring[l] = s;
            }
        }
    }

    /// Stores the last run's force and adds the measurements into `totals`.
    fn finish(mut self, totals: &mut ForceTotals) {
        self.scatter.flush();
        if MEASURE {
            let m = &self.measure;
            totals.spring_energy += (m.energy[0] + m.energy[1]) + (m.energy[2] + m.energy[3]);
            totals.damping_power +=
                (m.damping_power[0] + m.damping_power[1]) + (m.damping_power[2] + m.damping_power[3]);
            // The largest lane; on a tie the first spring.
            let best = (0..4).filter(|&l| m.max_stretch[l] > 0.0).max_by(|&i, &j| {
                m.max_stretch[i].total_cmp(&m.max_stretch[j]).then(m.max_spring[j].cmp(&m.max_spring[i]))
            });
            if let Some(l) = best {
                if m.max_stretch[l] > totals.max_stretch {
                    totals.max_stretch = m.max_stretch[l];
                    totals.max_stretch_spring = (self.first_index + m.max_spring[l]) as u32;
                }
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

/// The AVX kernel and the scalar one (wasm's) give the same bits: forces and measurements.
#[cfg(all(test, target_arch = "x86_64", target_feature = "avx"))]
mod kernel_tests {
    use super::*;
    use proptest::prelude::*;

    fn run<const MEASURE: bool>(
        springs: &[Spring],
        x: &[DVec3],
        v: &[DVec3],
        vector: bool,
    ) -> (Vec<u64>, ForceTotals) {
        let mut f = vec![DVec3::ZERO; x.len()];
        let mut totals = ForceTotals::default();
        if vector {
            spring_forces::<MEASURE>(springs, 7, x, v, &mut f, &mut totals);
        } else {
            spring_forces_scalar::<MEASURE>(springs, 7, x, v, &mut f, &mut totals);
        }
        (f.iter().flat_map(|p| p.to_array()).map(f64::to_bits).collect(), totals)
    }

    fn bits(t: &ForceTotals) -> [u64; 6] {
        [
            t.spring_energy.to_bits(),
            t.damping_power.to_bits(),
            t.drag_power.to_bits(),
            t.external_power.to_bits(),
            t.max_stretch.to_bits(),
            t.max_stretch_spring as u64,
        ]
    }

    proptest! {
        #[test]
        fn vector_and_scalar_spring_kernels_agree_bit_for_bit(
            n in 2usize..12,
            coords in prop::collection::vec(-2.0f64..2.0, 72),
            raw in prop::collection::vec((0usize..12, 1usize..12, 0.0f64..1.5, 0.0f64..900.0, 0.0f64..3.0, 0u8..4), 0..40),
            sorted in any::<bool>(),
        ) {
            // Particles (a few made to coincide, so some springs have zero length).
            let x: Vec<DVec3> = (0..n).map(|i| DVec3::new(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2])).collect();
            let mut x = x;
            if n > 3 { x[3] = x[2]; }
            let v: Vec<DVec3> = (0..n).map(|i| DVec3::new(coords[36 + 3 * i], coords[37 + 3 * i], coords[38 + 3 * i])).collect();
            let mut springs: Vec<Spring> = raw.iter().map(|&(a, db, rest, ks, kd, zero)| {
                let a = a % n;
                let b = (a + 1 + db % (n - 1)) % n;
                Spring { a: a as u32, b: b as u32, rest_length: if zero == 0 { 0.0 } else { rest }, stiffness: ks, damping: kd }
            }).collect();
            if sorted { springs.sort_by_key(|s| s.a); }
            let (fs, ts) = run::<true>(&springs, &x, &v, false);
            let (fv, tv) = run::<true>(&springs, &x, &v, true);
            prop_assert_eq!(&fs, &fv);
            prop_assert_eq!(bits(&ts), bits(&tv));
            let (fs0, _) = run::<false>(&springs, &x, &v, false);
            let (fv0, _) = run::<false>(&springs, &x, &v, true);
            prop_assert_eq!(&fs0, &fv0);
            prop_assert_eq!(&fs0, &fs);
        }
    }
}
