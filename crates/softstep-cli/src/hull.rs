//! Volume of the convex hull of the particles (quickhull, from parry3d).

use glam::DVec3;
use parry3d_f64::transformation::try_convex_hull;

/// Volume of the convex hull of `points`, m³; 0 when they are flat, collinear or too few.
pub fn volume(points: &[DVec3]) -> f64 {
    let pts: Vec<_> = points.iter().map(|p| parry3d_f64::math::Vec3::new(p.x, p.y, p.z)).collect();
    let Ok((vertices, faces)) = try_convex_hull(&pts) else {
        return 0.0;
    };
    // Divergence theorem: V = Σ over faces of (a · (b × c)) / 6 for outward-wound triangles.
    let v: f64 = faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| vertices[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    v.abs()
}
