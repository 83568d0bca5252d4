//! `softstep import`: an OBJ file's vertices become particles, optionally connected by springs.

use std::path::PathBuf;
use std::process::ExitCode;
use std::str::FromStr;

use softstep::scene::{EnvironmentDef, ParticleDef, SimulationDef, SpringDef, FORMAT};
use softstep::Scene;

use crate::error::{positive, CliError, CliResult};

/// How imported vertices are connected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Connect {
    /// No springs.
    None,
    /// The mesh's edges.
    Edges,
    /// Each vertex to its K nearest others.
    KNearest(usize),
    /// Every pair closer than R metres.
    Radius(f64),
}

impl FromStr for Connect {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "none" {
            return Ok(Connect::None);
        }
        if s == "edges" {
            return Ok(Connect::Edges);
        }
        if let Some(k) = s.strip_prefix("k-nearest=") {
            return match k.parse::<usize>() {
                Ok(k) if k > 0 => Ok(Connect::KNearest(k)),
                _ => Err(format!("k-nearest=K needs a whole number K ≥ 1, got `{k}`")),
            };
        }
        if let Some(r) = s.strip_prefix("radius=") {
            return positive(r).map(Connect::Radius).map_err(|e| format!("radius=R: {e}"));
        }
        Err(format!("`{s}` is not one of: none, edges, k-nearest=K, radius=R"))
    }
}

/// Arguments of `softstep import`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The OBJ file.
    pub file: PathBuf,
    /// Springs: none, edges (the mesh's edges; default when it has faces), k-nearest=K, radius=R.
    #[arg(long)]
    pub connect: Option<Connect>,
    /// Spring stiffness, N/m.
    #[arg(long, default_value = "10", value_parser = positive)]
    pub stiffness: f64,
    /// Spring damping, N·s/m.
    #[arg(long, default_value = "0.1")]
    pub damping: f64,
    /// Mass of each particle, kg.
    #[arg(long, default_value = "1", value_parser = positive)]
    pub mass: f64,
    /// Write the scene here instead of stdout.
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    if !args.damping.is_finite() || args.damping < 0.0 {
        return Err(CliError::Input(format!("--damping: must be a finite number ≥ 0, got {}", args.damping)));
    }
    let scene = import(&args)?;
    match &args.out {
        Some(path) => crate::output::write_text(path, &scene.to_json())?,
        None => print!("{}", scene.to_json()),
    }
    Ok(ExitCode::SUCCESS)
}

/// Builds the scene.
pub fn import(args: &Args) -> Result<Scene, CliError> {
    let path = &args.file;
    if path.is_dir() {
        return Err(CliError::file(path, "is a directory, not an OBJ file"));
    }
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
    let (models, _materials) =
        tobj::load_obj(path, &options).map_err(|e| CliError::file(path, format!("cannot read OBJ: {e}")))?;
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for m in &models {
        let base = positions.len() as u32;
        positions.extend(m.mesh.positions.chunks_exact(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]));
        for tri in m.mesh.indices.chunks_exact(3) {
            for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
                edges.push((base + a.min(b), base + a.max(b)));
            }
        }
    }
    if positions.is_empty() {
        return Err(CliError::file(path, "has no vertices"));
    }
    if let Some(i) = positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(CliError::file(path, format!("vertex {i} has a non-finite coordinate")));
    }
    let connect = args.connect.unwrap_or(if edges.is_empty() { Connect::None } else { Connect::Edges });
    let mut pairs: Vec<(u32, u32)> = match connect {
        Connect::None => Vec::new(),
        Connect::Edges => edges,
        Connect::KNearest(k) => k_nearest(&positions, k),
        Connect::Radius(r) => within_radius(&positions, r),
    };
    pairs.sort_unstable();
    pairs.dedup();
    pairs.retain(|(a, b)| a != b && positions[*a as usize] != positions[*b as usize]);

    let reach = positions.iter().flatten().fold(0f64, |m, c| m.max(c.abs()));
    let classic = EnvironmentDef::default();
    let fits = classic.world_box.is_some_and(|b| b.iter().all(|&s| reach <= 0.5 * s));
    let environment =
        if fits { classic } else { EnvironmentDef { world_box: Some([(3.0 * reach).ceil(); 3]), ..classic } };
    let name = path.file_stem().map_or("imported".to_string(), |s| s.to_string_lossy().into_owned());
    let scene = Scene {
        format: FORMAT.to_string(),
        name,
        description: Some(format!("imported from {} ({connect:?} springs)", path.display())),
        particles: positions
            .into_iter()
            .map(|p| ParticleDef { position: p, velocity: [0.0; 3], mass: args.mass, pinned: false })
            .collect(),
        springs: pairs
            .into_iter()
            .map(|(a, b)| SpringDef {
                a,
                b,
                stiffness: args.stiffness,
                damping: args.damping,
                rest_length: None,
            })
            .collect(),
        environment,
        simulation: SimulationDef::default(),
    };
    scene.validate(&path.display().to_string())?;
    Ok(scene)
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

fn k_nearest(p: &[[f64; 3]], k: usize) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let mut near: Vec<(f64, u32)> = Vec::with_capacity(p.len());
    for i in 0..p.len() {
        near.clear();
        near.extend((0..p.len()).filter(|&j| j != i).map(|j| (dist2(p[i], p[j]), j as u32)));
        let k = k.min(near.len());
        if k == 0 {
            continue;
        }
        near.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
        out.extend(near[..k].iter().map(|&(_, j)| ((i as u32).min(j), (i as u32).max(j))));
    }
    out
}

fn within_radius(p: &[[f64; 3]], r: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if dist2(p[i], p[j]) <= r * r {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}
