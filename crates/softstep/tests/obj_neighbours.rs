//! The OBJ importer's spatial connections (`k-nearest=K`, `radius=R`) through its spatial index
//! give what the definitions say — checked against an all-pairs search — and cost what an index
//! costs: a point cloud of tens of thousands of vertices connects in a fraction of a second,
//! where comparing every pair takes seconds.

use std::time::{Duration, Instant};

use proptest::prelude::*;
use softstep::obj::{self, Connect, ObjOptions};

fn cloud_text(points: &[[f64; 3]]) -> String {
    points.iter().map(|p| format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2])).collect()
}

fn springs(points: &[[f64; 3]], connect: Connect) -> Vec<(u32, u32)> {
    let options = ObjOptions { connect: Some(connect), ..ObjOptions::default() };
    let scene = obj::import(&cloud_text(points), "cloud.obj", &options).unwrap();
    scene.springs.iter().map(|s| (s.a, s.b)).collect()
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// All pairs: each vertex to the first vertex of each of the `k` nearest positions other than
/// its own (positions without ties in distance, so the answer is unique).
fn k_nearest_by_all_pairs(p: &[[f64; 3]], k: usize) -> Vec<(u32, u32)> {
    let first = |x: [f64; 3]| p.iter().position(|&q| q == x).unwrap() as u32;
    let mut out = Vec::new();
    for (i, &x) in p.iter().enumerate() {
        let mut others: Vec<(f64, u32)> =
            p.iter().filter(|&&q| q != x).map(|&q| (dist2(x, q), first(q))).collect();
        others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        others.dedup();
        out.extend(others.iter().take(k).map(|&(_, j)| ((i as u32).min(j), (i as u32).max(j))));
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// All pairs at most `r` apart, at distinct positions.
fn radius_by_all_pairs(p: &[[f64; 3]], r: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if p[i] != p[j] && dist2(p[i], p[j]) <= r * r {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

/// A cloud of `n` points with some vertices repeated (seams), from proptest's coordinates.
fn with_seams(points: Vec<[f64; 3]>, repeats: Vec<usize>) -> Vec<[f64; 3]> {
    let mut p = points;
    for r in repeats {
        let copy = p[r % p.len()];
        p.push(copy);
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn k_nearest_connects_each_vertex_to_its_k_nearest_other_positions(
        points in prop::collection::vec(prop::array::uniform3(-2.0f64..2.0), 1..60),
        repeats in prop::collection::vec(0usize..1000, 0..8),
        k in 1usize..8,
    ) {
        let p = with_seams(points, repeats);
        prop_assert_eq!(springs(&p, Connect::KNearest(k)), k_nearest_by_all_pairs(&p, k));
    }

    #[test]
    fn radius_connects_every_pair_within_r_ties_at_r_included(
        points in prop::collection::vec(prop::array::uniform3(0i32..5), 1..80),
        repeats in prop::collection::vec(0usize..1000, 0..8),
        r in prop::sample::select(vec![0.5, 1.0, 2.0f64.sqrt(), 1.5, 3.0f64.sqrt(), 2.0, 9.0]),
    ) {
        // Integer grid points: many pairs exactly at 1, √2, √3, 2 apart.
        let p = with_seams(points.iter().map(|c| c.map(f64::from)).collect(), repeats);
        prop_assert_eq!(springs(&p, Connect::Radius(r)), radius_by_all_pairs(&p, r));
    }
}

#[test]
fn a_seam_does_not_use_up_a_vertex_s_neighbours() {
    // Vertices 0 and 1 are one corner of a seam; k = 1 still reaches the nearest other corner
    // from each (vertex 3 reaches the seam, at its first vertex).
    let p = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 3.0, 0.0]];
    assert_eq!(springs(&p, Connect::KNearest(1)), vec![(0, 2), (0, 3), (1, 2)]);
    // −0 and +0 are one position.
    let q = [[0.0, 0.0, 0.0], [-0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    assert_eq!(springs(&q, Connect::KNearest(1)), vec![(0, 2), (1, 2)]);
}

/// A reproducible point cloud (a 64-bit LCG), filling a cube of side 10 m.
fn scattered(n: usize) -> Vec<[f64; 3]> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 10.0 - 5.0
    };
    (0..n).map(|_| [next(), next(), next()]).collect()
}

#[test]
fn a_large_point_cloud_connects_in_a_fraction_of_a_second() {
    // 40,000 vertices: 1.6e9 distances for an all-pairs search (seconds), ~1e6 tree visits here.
    let p = scattered(40_000);
    let text = cloud_text(&p);
    for (connect, least) in [(Connect::KNearest(12), 6 * p.len()), (Connect::Radius(0.35), p.len())] {
        let options = ObjOptions { connect: Some(connect), ..ObjOptions::default() };
        let start = Instant::now();
        let scene = obj::import(&text, "cloud.obj", &options).unwrap();
        let took = start.elapsed();
        assert_eq!(scene.particles.len(), p.len(), "every vertex of the point cloud");
        assert!(scene.springs.len() >= least, "{connect}: {} springs", scene.springs.len());
        assert!(took < Duration::from_secs(2), "{connect}: {took:?} for {} vertices", p.len());
    }
}
