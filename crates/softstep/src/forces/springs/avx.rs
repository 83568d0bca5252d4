//! The AVX spring loop: four springs at a time in registers. Compiled on every x86-64 build (the
//! whole loop in one `#[target_feature(enable = "avx")]` function, its helpers inlined into it)
//! and called only when the CPU has AVX ([`crate::forces::Kernel`]).

use std::arch::x86_64::*;

use glam::DVec3;

use super::{ForceTotals, SpringInput, SpringPass, COINCIDENT_LEN2};

/// Adds every spring's force to `f`: the scalar loop's arithmetic ([`super::spring_forces_scalar`])
/// in the same order, so the same bits, four springs at a time.
///
/// Springs go four at a time, all their arithmetic in AVX registers:
/// - each spring's separation `d = x_a − x_b` and `dv = v_a − v_b` is taken as an (x, y) pair and
///   a z, and the four pairs are transposed into lanes `dx, dy, dz` (six shuffles per quad); when
///   the four share their first particle (the usual case) its coordinates are loaded once and
///   broadcast; the spring constants come from the four springs' rows of the material table, an
///   (L, ks) pair each, transposed like the separations, and a kd each;
/// - the force law runs once for four springs: one `sqrt`, one division (the divider's throughput
///   bounds a scalar loop; IEEE 754 rounds both exactly, so lanes give the scalar bits), and no fused multiply–adds (they would round
///   differently from wasm); the division is `1/|d|²`, so it runs beside the square root instead
///   of waiting for it (`1/|d| = |d| · 1/|d|²`), and the damping term `kd (dv·d)/|d|²` does not
///   wait for the square root at all;
/// - the forces are transposed back and scattered in spring order: `f_b` as an (x, y) pair and a
///   z, and the force on `a` summed in registers over the run of springs that share their first
///   particle (every preset, and the benchmark lattice, emits a particle's springs together) and
///   stored once, which breaks the store-to-load chain through memory a naive `f[a] -= F` puts
///   on every spring.
///
/// With `MEASURE` the energy, damping power and worst stretch are kept in four lanes (spring `s`
/// of the pass in lane `s mod 4`), which the scalar loop reproduces.
///
/// # Safety
/// The CPU must support AVX (`is_x86_feature_detected!("avx")`), and `f` must be as
/// [`super::serial_spring_forces`] needs it.
#[target_feature(enable = "avx")]
pub(super) unsafe fn spring_forces<const MEASURE: bool>(
    input: SpringInput<'_>,
    f: *mut DVec3,
    totals: &mut ForceTotals,
) {
    let SpringInput { springs, materials, x, v, .. } = input;
    let Some(mut pass) = SpringPass::<MEASURE>::new(input, f) else { return };
    let mp = materials.as_ptr() as *const f64;
    let xp = x.as_ptr() as *const f64;
    let vp = v.as_ptr() as *const f64;
    let fp = pass.scatter.f as *mut f64;
    let mut quads = springs.chunks_exact(4);
    // SAFETY (whole block): the caller guarantees AVX (this function's contract). `Model`
    // guarantees every spring's ends are in range (`check_spring`), `x`, `v` and `f` have
    // `model.len()` entries (asserted by `accelerations`), and `DVec3` is three packed f64, so
    // particle `i`'s coordinates are `p[3i..3i + 3]`; every spring's material row is in the
    // table, and a `Material` is three f64 (`repr(C)`: L, ks, kd), row `m` at `mp[3m..3m + 3]`.
    unsafe {
        let zero = _mm256_setzero_pd();
        let one = _mm256_set1_pd(1.0);
        let min_len2 = _mm256_set1_pd(COINCIDENT_LEN2);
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
            // Separations in lanes. Usually the four springs share their first particle (a
            // particle's springs come together): its coordinates are loaded once and broadcast.
            let shared = ends[0].0 == ends[3].0 && ends[1].0 == ends[0].0 && ends[2].0 == ends[0].0;
            // Written out, not `ends.map(..)`: a closure here has this function's AVX, which
            // `array::map` (compiled without it) cannot inline, so it would be a call per quad.
            let offset = |(a, b): (u32, u32)| (3 * a as usize, 3 * b as usize);
            let offsets = [offset(ends[0]), offset(ends[1]), offset(ends[2]), offset(ends[3])];
            let (dx, dy, dz) = separation(xp, shared, &offsets);
            let (dvx, dvy, dvz) = separation(vp, shared, &offsets);
            // The constants: the four springs' rows, (L, ks) pairs transposed, and the kd's.
            let row = |k: usize| mp.add(3 * q[k].material as usize);
            let rows = [row(0), row(1), row(2), row(3)];
            let lo = _mm256_set_m128d(_mm_loadu_pd(rows[2]), _mm_loadu_pd(rows[0])); // [L0 ks0 | L2 ks2]
            let hi = _mm256_set_m128d(_mm_loadu_pd(rows[3]), _mm_loadu_pd(rows[1])); // [L1 ks1 | L3 ks3]
            let rest = _mm256_unpacklo_pd(lo, hi);
            let ks = _mm256_unpackhi_pd(lo, hi);
            let kd = _mm256_set_pd(*rows[3].add(2), *rows[2].add(2), *rows[1].add(2), *rows[0].add(2));
            // The force law (the scalar loop's `SpringPass::add`, lane by lane).
            let len2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let len = _mm256_sqrt_pd(len2);
            let coincident = _mm256_cmp_pd(len2, min_len2, _CMP_LT_OQ);
            let inv2 = _mm256_andnot_pd(coincident, _mm256_div_pd(one, len2));
            let inv = _mm256_mul_pd(len, inv2);
            let stretch = _mm256_sub_pd(len, rest);
            let dot = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dvx, dx), _mm256_mul_pd(dvy, dy)),
                _mm256_mul_pd(dvz, dz),
            );
            let m = _mm256_add_pd(
                _mm256_mul_pd(_mm256_mul_pd(ks, stretch), inv),
                _mm256_mul_pd(_mm256_mul_pd(kd, dot), inv2),
            );
            let (fx, fy, fz) = (_mm256_mul_pd(dx, m), _mm256_mul_pd(dy, m), _mm256_mul_pd(dz, m));
            if MEASURE {
                let e = _mm256_mul_pd(_mm256_mul_pd(ks, stretch), stretch);
                energy = _mm256_add_pd(energy, e);
                let rate = _mm256_mul_pd(dot, inv);
                damping = _mm256_add_pd(damping, _mm256_mul_pd(_mm256_mul_pd(kd, rate), rate));
                let longer = _mm256_and_pd(
                    _mm256_cmp_pd(rest, zero, _CMP_GT_OQ),
                    _mm256_cmp_pd(len, _mm256_mul_pd(max_stretch, rest), _CMP_GT_OQ),
                );
                // Divide only for a new maximum (rare once the pass is under way: the divider is busy).
                if _mm256_movemask_pd(longer) != 0 {
                    max_stretch = _mm256_blendv_pd(max_stretch, _mm256_div_pd(len, rest), longer);
                    max_spring = _mm256_blendv_pd(max_spring, index, longer);
                }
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
                    let p = fp.wrapping_add(3 * run_a);
                    _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), run_xy));
                    *p.add(2) += run_z;
                    run_xy = _mm_setzero_pd();
                    run_z = 0.0;
                    run_a = a;
                }
                run_xy = _mm_sub_pd(run_xy, fxy[k]);
                run_z -= fzs[k];
                // `b != a`, so this store never aliases the pending run sum.
                let p = fp.wrapping_add(3 * b);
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
            m.max_spring = [spring[0] as usize, spring[1] as usize, spring[2] as usize, spring[3] as usize];
        }
    }
    let done = springs.len() - quads.remainder().len();
    pass.finish_from(done, input, totals);
}

/// `q_a − q_b` of four springs in lanes (x, y, z), for `q` positions or velocities (flat,
/// particle `i` at `[3i..3i + 3]`; `offsets` are the springs' `(3a, 3b)`). Each spring is taken
/// as an (x, y) pair and a z, and the pairs are transposed: `[x0 y0 | x2 y2]` and
/// `[x1 y1 | x3 y3]` unpack to `[x0 x1 | x2 x3]` and `[y0 y1 | y2 y3]`. When all four start at
/// the same particle its coordinates are loaded once and broadcast: the same subtractions, so the
/// same bits.
///
/// Not a `#[target_feature]` function itself: a closure in one has its AVX, which `array::map`
/// (compiled without it) could not inline. `#[inline(always)]` puts it, and the intrinsics it
/// calls, into [`spring_forces`], where AVX is enabled.
///
/// # Safety
/// The offsets must be in range for `q`, and the CPU must support AVX.
#[inline(always)]
unsafe fn separation(
    q: *const f64,
    shared: bool,
    offsets: &[(usize, usize); 4],
) -> (__m256d, __m256d, __m256d) {
    let pair = |i: usize| _mm_loadu_pd(q.add(i));
    let lanes = |p: [__m128d; 4]| {
        let lo = _mm256_set_m128d(p[2], p[0]);
        let hi = _mm256_set_m128d(p[3], p[1]);
        (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi))
    };
    let z = |k: usize| *q.add(offsets[k].1 + 2);
    if shared {
        let a = offsets[0].0;
        let (bx, by) = lanes(offsets.map(|(_, b)| pair(b)));
        let bz = _mm256_set_pd(z(3), z(2), z(1), z(0));
        (
            _mm256_sub_pd(_mm256_set1_pd(*q.add(a)), bx),
            _mm256_sub_pd(_mm256_set1_pd(*q.add(a + 1)), by),
            _mm256_sub_pd(_mm256_set1_pd(*q.add(a + 2)), bz),
        )
    } else {
        let (dx, dy) = lanes(offsets.map(|(a, b)| _mm_sub_pd(pair(a), pair(b))));
        let dz = |k: usize| *q.add(offsets[k].0 + 2) - z(k);
        (dx, dy, _mm256_set_pd(dz(3), dz(2), dz(1), dz(0)))
    }
}
