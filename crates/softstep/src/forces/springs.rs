//! The spring pass: every spring's force law, scattered into the particles' forces, with the
//! measurements of the measuring variant. Three loops do the same operations in the same order,
//! so they give the same bits: the scalar loop here (the definition), an AVX loop (`avx.rs`, four
//! springs in one register), compiled on every x86-64 build and taken when the CPU has AVX
//! ([`super::Kernel`], detected at run time), and a wasm SIMD loop (`simd128.rs`, four springs as
//! two pairs of lanes), compiled in and always taken when wasm is built with `+simd128`.

use glam::DVec3;

use super::ForceTotals;
use crate::model::{Material, PackedSpring};

#[cfg(target_arch = "x86_64")]
mod avx;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd128;

/// Squared separation, m², below which a spring's ends count as coincident and it exerts no
/// force: the smallest normal f64 (ends closer than 1.5e-154 m), so `1/|d|²` stays finite.
pub(crate) const COINCIDENT_LEN2: f64 = f64::MIN_POSITIVE;

/// What a spring pass reads: a run of the model's springs and the state they act in.
#[derive(Clone, Copy)]
pub(super) struct SpringInput<'a> {
    /// The springs of this pass (all of them, or one worker's share), in the model's compact
    /// form: ends and a row of `materials`.
    pub springs: &'a [PackedSpring],
    /// The model's table of spring constants (every row a spring of the pass names is in range).
    pub materials: &'a [Material],
    /// The model's index of `springs[0]`, so the worst stretch is reported by model index.
    pub first_index: usize,
    /// Positions, m.
    pub x: &'a [DVec3],
    /// Velocities, m/s.
    pub v: &'a [DVec3],
}

/// The spring pass on the calling thread, with the active [`super::Kernel`]: four springs at a
/// time with AVX (x86-64, chosen at run time) or wasm SIMD (chosen at compile time), one at a
/// time otherwise. The force on particle `i` is added at `f.wrapping_add(i)` (`f`: the forces).
///
/// # Safety
/// `f.wrapping_add(i)` must be valid for reads and writes, and touched by no other thread, for
/// every end `i` of `input.springs` (which `Model` keeps in range for `x` and `v`).
#[inline(always)]
pub(super) unsafe fn serial_spring_forces<const MEASURE: bool>(
    input: SpringInput<'_>,
    f: *mut DVec3,
    totals: &mut ForceTotals,
) {
    #[cfg(target_arch = "x86_64")]
    if super::kernel::avx_active() {
        // SAFETY: the AVX kernel is active only on a CPU that has AVX (`Kernel::best`,
        // `set_kernel`).
        unsafe { avx::spring_forces::<MEASURE>(input, f, totals) };
        return;
    }
    // SAFETY (both): `f` is valid at every spring end (this function's contract).
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    unsafe {
        simd128::spring_forces::<MEASURE>(input, f, totals)
    };
    #[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
    unsafe {
        spring_forces_scalar::<MEASURE>(input, f, totals)
    };
}

/// The spring pass one spring at a time, for CPUs without AVX (or with the scalar kernel chosen)
/// and wasm without SIMD: the definition the vector loops follow (scalar and vector square roots
/// and divisions round alike; the same [`Scatter`] run sums; the same four measurement lanes), so
/// they give its bits.
///
/// # Safety
/// As [`serial_spring_forces`].
#[inline(always)]
#[cfg_attr(all(target_arch = "wasm32", target_feature = "simd128"), allow(dead_code))]
unsafe fn spring_forces_scalar<const MEASURE: bool>(
    input: SpringInput<'_>,
    f: *mut DVec3,
    totals: &mut ForceTotals,
) {
    let Some(pass) = SpringPass::<MEASURE>::new(input, f) else { return };
    pass.finish_from(0, input, totals);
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
    /// Σ ks (|d| − L)², J (twice the spring energy).
    energy: [f64; 4],
    /// Σ kd ((dv·d)/|d|)², W.
    damping_power: [f64; 4],
    /// Largest |d| / L of the lane (a spring replaces the lane's maximum when |d| > max·L).
    max_stretch: [f64; 4],
    /// Index in the pass of the spring with that stretch.
    max_spring: [usize; 4],
}

impl<const MEASURE: bool> SpringPass<MEASURE> {
    fn new(input: SpringInput<'_>, f: *mut DVec3) -> Option<Self> {
        let first = input.springs.first()?;
        Some(SpringPass {
            scatter: Scatter { f, run_a: first.a as usize, run_force: DVec3::ZERO },
            first_index: input.first_index,
            measure: Lanes::default(),
        })
    }

    /// Spring `s` of the pass: its force law, its scatter and its measurement.
    ///
    /// # Safety
    /// The spring's ends must be in range for `x`, `v` and the pass's `f`.
    #[inline(always)]
    unsafe fn add(&mut self, s: usize, sp: &PackedSpring, materials: &[Material], x: &[DVec3], v: &[DVec3]) {
        let (a, b) = (sp.a as usize, sp.b as usize);
        debug_assert!(a < x.len() && b < x.len() && a != b);
        debug_assert!((sp.material as usize) < materials.len());
        let c = materials.get_unchecked(sp.material as usize);
        let d = *x.get_unchecked(a) - *x.get_unchecked(b);
        let dv = *v.get_unchecked(a) - *v.get_unchecked(b);
        let len2 = d.length_squared();
        let len = len2.sqrt();
        // The division is 1/|d|², so it starts with the square root instead of after it (both
        // are long-latency; the spring pass waits on them), and 1/|d| = |d| · 1/|d|². Ends
        // closer than `COINCIDENT_LEN2` give no force, as exactly coincident ones must (no
        // direction).
        let inv_len2 = if len2 < COINCIDENT_LEN2 { 0.0 } else { 1.0 / len2 };
        let inv_len = len * inv_len2;
        let stretch = len - c.rest_length;
        let dot = dv.dot(d);
        // On b: d/|d| · (ks (|d| − L) + kd (dv·d)/|d|), the damping term written
        // kd (dv·d)/|d|² so it does not wait for the square root.
        let force = d * (c.stiffness * stretch * inv_len + c.damping * dot * inv_len2);
        self.scatter.add(sp, force);
        if MEASURE {
            let m = &mut self.measure;
            let l = s % 4;
            m.energy[l] += c.stiffness * stretch * stretch; // twice the energy: halved at the end
            let rate = dot * inv_len; // d|d|/dt
            m.damping_power[l] += c.damping * rate * rate;
            // Compare by multiplication; divide only for a new maximum.
            if c.rest_length > 0.0 && len > m.max_stretch[l] * c.rest_length {
                m.max_stretch[l] = len / c.rest_length;
                m.max_spring[l] = s;
            }
        }
    }

    /// Springs `start..` of the pass one at a time (all of them in the scalar loop, the last
    /// fewer-than-four in the vector ones), then [`SpringPass::finish`].
    fn finish_from(mut self, start: usize, input: SpringInput<'_>, totals: &mut ForceTotals) {
        let SpringInput { springs, materials, x, v, .. } = input;
        for (s, sp) in springs.iter().enumerate().skip(start) {
            // SAFETY: `Model` guarantees every spring's ends are in range (`check_spring`) and
            // its row in the table, and `x` and `v` have `model.len()` entries (asserted by
            // `accelerations`).
            unsafe { self.add(s, sp, materials, x, v) };
        }
        self.finish(totals);
    }

    /// Stores the last run's force and adds the measurements into `totals`.
    fn finish(mut self, totals: &mut ForceTotals) {
        self.scatter.flush();
        if MEASURE {
            let m = &self.measure;
            // Halving is exact, so this is Σ ½ ks (|d| − L)² to the bit, one multiplication a spring cheaper.
            totals.spring_energy += 0.5 * ((m.energy[0] + m.energy[1]) + (m.energy[2] + m.energy[3]));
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

/// Adds spring forces into `f`, keeping the running sum for the current first particle.
struct Scatter {
    /// Particle `i`'s force is at `f.wrapping_add(i)`.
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
    unsafe fn add(&mut self, sp: &PackedSpring, force: DVec3) {
        let a = sp.a as usize;
        if a != self.run_a {
            *self.f.wrapping_add(self.run_a) += self.run_force;
            self.run_force = DVec3::ZERO;
            self.run_a = a;
        }
        self.run_force -= force;
        // `b != a`, so this store never aliases the pending run sum.
        *self.f.wrapping_add(sp.b as usize) += force;
    }

    fn flush(&mut self) {
        // SAFETY: `run_a` is a spring end, in range.
        unsafe { *self.f.wrapping_add(self.run_a) += self.run_force };
        self.run_force = DVec3::ZERO;
    }
}

/// The AVX kernel and the scalar one (wasm's) give the same bits: forces and measurements. Runs on
/// every x86-64 build; skipped, with a message, on a CPU without AVX.
#[cfg(all(test, target_arch = "x86_64"))]
mod kernel_tests {
    use super::*;
    use crate::model::{Environment, Model, Spring};
    use proptest::prelude::*;

    fn run<const MEASURE: bool>(
        model: &Model,
        x: &[DVec3],
        v: &[DVec3],
        vector: bool,
    ) -> (Vec<u64>, ForceTotals) {
        let mut f = vec![DVec3::ZERO; x.len()];
        let mut totals = ForceTotals::default();
        let springs = model.springs();
        let input =
            SpringInput { springs: springs.packed(), materials: springs.materials(), first_index: 7, x, v };
        if vector {
            assert!(std::arch::is_x86_feature_detected!("avx"));
            // SAFETY: the CPU has AVX (just checked).
            unsafe { avx::spring_forces::<MEASURE>(input, f.as_mut_ptr(), &mut totals) };
        } else {
            // SAFETY: `f` has an entry for every particle.
            unsafe { spring_forces_scalar::<MEASURE>(input, f.as_mut_ptr(), &mut totals) };
        }
        (f.iter().flat_map(|p| p.to_array()).map(f64::to_bits).collect(), totals)
    }

    proptest! {
        #[test]
        fn vector_and_scalar_spring_kernels_agree_bit_for_bit(
            n in 2usize..12,
            coords in prop::collection::vec(-2.0f64..2.0, 72),
            raw in prop::collection::vec((0usize..12, 1usize..12, 0.0f64..1.5, 0.0f64..900.0, 0.0f64..3.0, 0u8..4), 0..40),
            sorted in any::<bool>(),
        ) {
            if !std::arch::is_x86_feature_detected!("avx") {
                static SKIPPED: std::sync::Once = std::sync::Once::new();
                SKIPPED.call_once(|| eprintln!("skipped: this CPU has no AVX, so there is no AVX kernel to compare"));
                return Ok(());
            }
            // Particles (a few made to coincide, so some springs have zero length).
            let x: Vec<DVec3> = (0..n).map(|i| DVec3::new(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2])).collect();
            let mut x = x;
            if n > 3 { x[3] = x[2]; }
            // And two closer than `COINCIDENT_LEN2` allows, where 1/|d|² would overflow.
            if n > 5 { x[4] = DVec3::ZERO; x[5] = DVec3::new(1e-160, 0.0, 0.0); }
            let v: Vec<DVec3> = (0..n).map(|i| DVec3::new(coords[36 + 3 * i], coords[37 + 3 * i], coords[38 + 3 * i])).collect();
            let mut springs: Vec<Spring> = raw.iter().map(|&(a, db, rest, ks, kd, zero)| {
                let a = a % n;
                let b = (a + 1 + db % (n - 1)) % n;
                Spring { a: a as u32, b: b as u32, rest_length: if zero == 0 { 0.0 } else { rest }, stiffness: ks, damping: kd }
            }).collect();
            if sorted { springs.sort_by_key(|s| s.a); }
            // A few springs share their constants (rows of the model's table), as a lattice's do.
            for k in (3..springs.len()).step_by(3) { let c = springs[k - 3]; springs[k] = Spring { a: springs[k].a, b: springs[k].b, ..c }; }
            let mut model = Model::new(Environment::default()).unwrap();
            for _ in 0..n { model.add_particle(1.0, false).unwrap(); }
            for sp in &springs { model.add_spring(*sp).unwrap(); }
            let model = &model;
            let (fs, ts) = run::<true>(model, &x, &v, false);
            let (fv, tv) = run::<true>(model, &x, &v, true);
            prop_assert_eq!(&fs, &fv);
            prop_assert_eq!(ts.to_bits(), tv.to_bits());
            let (fs0, _) = run::<false>(model, &x, &v, false);
            let (fv0, _) = run::<false>(model, &x, &v, true);
            prop_assert_eq!(&fs0, &fv0);
            prop_assert_eq!(&fs0, &fs);
        }
    }
}
