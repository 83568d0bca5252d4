//! The wasm SIMD spring loop: four springs at a time as two pairs of `f64x2` lanes.

use core::arch::wasm32::*;

use glam::DVec3;

use super::{ForceTotals, SpringPass};
use crate::model::Spring;

/// Adds every spring's force to `f`: the wasm counterpart of the AVX loop (`avx.rs`), with the
/// same operations in the same order as [`super::spring_forces_scalar`], so the same bits.
///
/// wasm SIMD has two f64 lanes, so a quad of springs is two pairs. For each pair:
/// - the separations are taken as (x, y) pairs and a z, and shuffled into lanes `dx, dy, dz`;
/// - the constants come from the two 32-byte `Spring`s as (ends, L) and (ks, kd) pairs;
/// - one `f64x2.sqrt` and one `f64x2.div` serve two springs (IEEE 754 rounds them exactly, as
///   the scalar instructions; wasm has no fused multiply–add, so nothing else rounds apart);
/// - the forces are shuffled back into (x, y) pairs and scattered in spring order, the force on
///   the first particle summed in registers over its run ([`super::Scatter`]'s rule).
///
/// The measurements go to four lanes (spring `s` of the pass in lane `s mod 4`): the quad's
/// first pair in lanes 0–1, its second in lanes 2–3, as the scalar loop does.
#[inline(always)]
pub(super) fn spring_forces<const MEASURE: bool>(
    springs: &[Spring],
    first_index: usize,
    x: &[DVec3],
    v: &[DVec3],
    f: &mut [DVec3],
    totals: &mut ForceTotals,
) {
    let Some(mut pass) = SpringPass::<MEASURE>::new(springs, first_index, f) else { return };
    let xp = x.as_ptr() as *const f64;
    let vp = v.as_ptr() as *const f64;
    let fp = pass.scatter.f as *mut f64;
    let mut quads = springs.chunks_exact(4);
    // SAFETY (whole block): `Model` guarantees every spring's ends are in range (`check_spring`),
    // `x`, `v` and `f` have `model.len()` entries (asserted by `accelerations`), and `DVec3` is
    // three packed f64, so particle `i`'s coordinates are `p[3i..3i + 3]`; wasm loads and stores
    // need no alignment. A `Spring` is 32 bytes (`repr(C)`: the indices, then L, ks, kd), read
    // here as four f64 of which the first is not used as a number.
    unsafe {
        let mut run_a = pass.scatter.run_a;
        let mut run_xy = f64x2_splat(0.0);
        let mut run_z = 0.0f64;
        let zero = f64x2_splat(0.0);
        let mut energy = [zero; 2];
        let mut damping = [zero; 2];
        let mut max_stretch = [zero; 2];
        let mut max_spring = [zero; 2];
        let mut index = [f64x2(0.0, 1.0), f64x2(2.0, 3.0)];
        for q in quads.by_ref() {
            let mut fxy = [zero; 4];
            let mut fz = [0.0; 4];
            for (h, pair) in q.chunks_exact(2).enumerate() {
                let ends = [
                    (3 * pair[0].a as usize, 3 * pair[0].b as usize),
                    (3 * pair[1].a as usize, 3 * pair[1].b as usize),
                ];
                let mut dxy = [zero; 2];
                let mut dvxy = [zero; 2];
                let mut dz = [0.0; 2];
                let mut dvz = [0.0; 2];
                for k in 0..2 {
                    let (a, b) = ends[k];
                    let load = |p: *const f64| v128_load(p as *const v128);
                    dxy[k] = f64x2_sub(load(xp.add(a)), load(xp.add(b)));
                    dvxy[k] = f64x2_sub(load(vp.add(a)), load(vp.add(b)));
                    dz[k] = *xp.add(a + 2) - *xp.add(b + 2);
                    dvz[k] = *vp.add(a + 2) - *vp.add(b + 2);
                }
                let (dx, dy) = (i64x2_shuffle::<0, 2>(dxy[0], dxy[1]), i64x2_shuffle::<1, 3>(dxy[0], dxy[1]));
                let dz = f64x2(dz[0], dz[1]);
                let (dvx, dvy) =
                    (i64x2_shuffle::<0, 2>(dvxy[0], dvxy[1]), i64x2_shuffle::<1, 3>(dvxy[0], dvxy[1]));
                let dvz = f64x2(dvz[0], dvz[1]);
                let base = pair.as_ptr() as *const f64;
                let (e0, c0) = (v128_load(base as *const v128), v128_load(base.add(2) as *const v128));
                let (e1, c1) = (v128_load(base.add(4) as *const v128), v128_load(base.add(6) as *const v128));
                let rest = i64x2_shuffle::<1, 3>(e0, e1);
                let (ks, kd) = (i64x2_shuffle::<0, 2>(c0, c1), i64x2_shuffle::<1, 3>(c0, c1));
                // The force law (the scalar loop's `SpringPass::add`, lane by lane).
                let len2 = f64x2_add(f64x2_add(f64x2_mul(dx, dx), f64x2_mul(dy, dy)), f64x2_mul(dz, dz));
                let len = f64x2_sqrt(len2);
                let inv = v128_andnot(f64x2_div(f64x2_splat(1.0), len), f64x2_eq(len2, zero));
                let stretch = f64x2_sub(len, rest);
                let dot = f64x2_add(f64x2_add(f64x2_mul(dvx, dx), f64x2_mul(dvy, dy)), f64x2_mul(dvz, dz));
                let rate = f64x2_mul(dot, inv);
                let m = f64x2_mul(f64x2_add(f64x2_mul(ks, stretch), f64x2_mul(kd, rate)), inv);
                let (fx, fy, fzs) = (f64x2_mul(dx, m), f64x2_mul(dy, m), f64x2_mul(dz, m));
                if MEASURE {
                    let e = f64x2_mul(f64x2_mul(f64x2_mul(f64x2_splat(0.5), ks), stretch), stretch);
                    energy[h] = f64x2_add(energy[h], e);
                    damping[h] = f64x2_add(damping[h], f64x2_mul(f64x2_mul(kd, rate), rate));
                    let longer =
                        v128_and(f64x2_gt(rest, zero), f64x2_gt(len, f64x2_mul(max_stretch[h], rest)));
                    max_stretch[h] = v128_bitselect(f64x2_div(len, rest), max_stretch[h], longer);
                    max_spring[h] = v128_bitselect(index[h], max_spring[h], longer);
                    index[h] = f64x2_add(index[h], f64x2_splat(4.0));
                }
                fxy[2 * h] = i64x2_shuffle::<0, 2>(fx, fy);
                fxy[2 * h + 1] = i64x2_shuffle::<1, 3>(fx, fy);
                fz[2 * h] = f64x2_extract_lane::<0>(fzs);
                fz[2 * h + 1] = f64x2_extract_lane::<1>(fzs);
            }
            // Scattered in spring order.
            for k in 0..4 {
                let (a, b) = (q[k].a as usize, q[k].b as usize);
                if a != run_a {
                    let p = fp.add(3 * run_a);
                    v128_store(p as *mut v128, f64x2_add(v128_load(p as *const v128), run_xy));
                    *p.add(2) += run_z;
                    run_xy = zero;
                    run_z = 0.0;
                    run_a = a;
                }
                run_xy = f64x2_sub(run_xy, fxy[k]);
                run_z -= fz[k];
                // `b != a`, so this store never aliases the pending run sum.
                let p = fp.add(3 * b);
                v128_store(p as *mut v128, f64x2_add(v128_load(p as *const v128), fxy[k]));
                *p.add(2) += fz[k];
            }
        }
        // Hand the registers back to the scalar pass for the last springs.
        pass.scatter.run_a = run_a;
        pass.scatter.run_force =
            DVec3::new(f64x2_extract_lane::<0>(run_xy), f64x2_extract_lane::<1>(run_xy), run_z);
        if MEASURE {
            let m = &mut pass.measure;
            for h in 0..2 {
                m.energy[2 * h] = f64x2_extract_lane::<0>(energy[h]);
                m.energy[2 * h + 1] = f64x2_extract_lane::<1>(energy[h]);
                m.damping_power[2 * h] = f64x2_extract_lane::<0>(damping[h]);
                m.damping_power[2 * h + 1] = f64x2_extract_lane::<1>(damping[h]);
                m.max_stretch[2 * h] = f64x2_extract_lane::<0>(max_stretch[h]);
                m.max_stretch[2 * h + 1] = f64x2_extract_lane::<1>(max_stretch[h]);
                m.max_spring[2 * h] = f64x2_extract_lane::<0>(max_spring[h]) as usize;
                m.max_spring[2 * h + 1] = f64x2_extract_lane::<1>(max_spring[h]) as usize;
            }
        }
    }
    let base = springs.len() - quads.remainder().len();
    for (r, sp) in quads.remainder().iter().enumerate() {
        // SAFETY: as above.
        unsafe { pass.add(base + r, sp, x, v) };
    }
    pass.finish(totals);
}
