//! A small Wavefront OBJ reader for the browser: vertices become 1 kg particles, and every edge
//! of a face (`f`) or polyline (`l`) becomes a spring at its initial length. Enough for the
//! sandbox's "open an OBJ file"; the CLI's `import` offers more (hulls, scaling).

use softstep::scene::{EnvironmentDef, ParticleDef, Scene, SimulationDef, SpringDef, FORMAT};
use softstep::SceneError;

/// Stiffness and damping of the springs made from an OBJ's edges (the classic box's).
pub const OBJ_STIFFNESS: f64 = 5.0;
/// See [`OBJ_STIFFNESS`].
pub const OBJ_DAMPING: f64 = 0.1;

/// Parses OBJ text into a scene named `name`. The mesh is centred and scaled to fit a 6 m cube
/// inside the default 15 m world box.
pub fn scene_from_obj(text: &str, name: &str, origin: &str) -> Result<Scene, SceneError> {
    let err = |line: usize, problem: String| SceneError {
        origin: origin.to_string(),
        path: if line == 0 { String::new() } else { format!("line {line}") },
        problem,
    };
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for (ln, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let Some(tag) = words.next() else { continue };
        match tag {
            "v" => {
                let coords: Vec<f64> = words
                    .take(3)
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|e| err(ln + 1, format!("a vertex needs three numbers: {e} in `{line}`")))?;
                if coords.len() < 3 || coords.iter().any(|c| !c.is_finite()) {
                    return Err(err(ln + 1, format!("a vertex needs three finite numbers, got `{line}`")));
                }
                vertices.push([coords[0], coords[1], coords[2]]);
            }
            "f" | "l" => {
                let n = vertices.len() as i64;
                let idx: Vec<u32> = words
                    .map(|w| {
                        let first = w.split('/').next().unwrap_or("");
                        let k: i64 =
                            first.parse().map_err(|_| err(ln + 1, format!("`{w}` is not a vertex index")))?;
                        let k = if k < 0 { n + k } else { k - 1 };
                        if k < 0 || k >= n {
                            return Err(err(ln + 1, format!("vertex {w} does not exist (there are {n})")));
                        }
                        Ok(k as u32)
                    })
                    .collect::<Result<_, _>>()?;
                if idx.len() < 2 {
                    return Err(err(ln + 1, format!("`{tag}` needs at least two vertices")));
                }
                let closed = tag == "f" && idx.len() > 2;
                let pairs = idx.len() - usize::from(!closed);
                for k in 0..pairs {
                    let (a, b) = (idx[k], idx[(k + 1) % idx.len()]);
                    if a != b {
                        edges.push((a.min(b), a.max(b)));
                    }
                }
            }
            _ => {} // normals, texture coordinates, groups, materials: not physics
        }
    }
    if vertices.is_empty() {
        return Err(err(0, "no vertices (`v x y z` lines): not an OBJ mesh".to_string()));
    }
    edges.sort_unstable();
    edges.dedup();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for v in &vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let scale = if extent > 0.0 { 6.0 / extent } else { 1.0 };
    let particles = vertices
        .iter()
        .map(|v| ParticleDef {
            position: std::array::from_fn(|k| (v[k] - 0.5 * (lo[k] + hi[k])) * scale),
            velocity: [0.0; 3],
            mass: 1.0,
            pinned: false,
        })
        .collect();
    let springs = edges
        .into_iter()
        .map(|(a, b)| SpringDef { a, b, stiffness: OBJ_STIFFNESS, damping: OBJ_DAMPING, rest_length: None })
        .collect();
    let scene = Scene {
        format: FORMAT.to_string(),
        name: name.to_string(),
        description: Some(format!("imported from {origin}")),
        particles,
        springs,
        environment: EnvironmentDef::default(),
        simulation: SimulationDef::default(),
    };
    scene.validate(origin)?;
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quad_gives_four_particles_and_its_four_edges() {
        let scene = scene_from_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", "q", "q.obj").unwrap();
        assert_eq!(scene.particles.len(), 4);
        assert_eq!(scene.springs.len(), 4);
    }

    #[test]
    fn a_bad_index_names_the_line() {
        let e = scene_from_obj("v 0 0 0\nv 1 0 0\nf 1 2 7\n", "q", "q.obj").unwrap_err();
        assert_eq!(e.path, "line 3");
    }
}
