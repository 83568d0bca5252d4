//! The solvers' own knobs that `run` and `bench` both take, and how a refused step setting is
//! named as the flag that set it.

use softstep::ode::{ConstraintSolver, ControlError, StepControl};

use crate::error::CliError;

/// Substeps and iterations of the position-based and projective solvers.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SolverKnobs {
    /// Substeps per step of the position-based solvers (xpbd, pbd, soft-step), 1 to 10000. Default 10.
    #[arg(long)]
    pub substeps: Option<u32>,
    /// Constraint sweeps per substep of the position-based solvers (xpbd, pbd, soft-step), 1 to 10000. Default 1.
    #[arg(long)]
    pub iterations: Option<u32>,
    /// Local–global iterations per step of projective-dynamics, 1 to 10000. Default 10.
    #[arg(long, value_name = "N")]
    pub projective_iterations: Option<u32>,
    /// How xpbd sweeps its constraints (pbd and soft-step always sweep in order). Default gauss-seidel.
    #[arg(long, value_enum, value_name = "SOLVER")]
    pub constraint_solver: Option<SolverChoice>,
    /// Over-relaxation ω of the Jacobi sweep, between 0 and 2 (both excluded). Default 1.5.
    #[arg(long, value_name = "OMEGA")]
    pub jacobi_relaxation: Option<f64>,
}

/// `--constraint-solver`'s choices, the engine's [`ConstraintSolver`] by its scene-file names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverChoice {
    /// Every constraint in the model's order, each from the positions the previous one left.
    GaussSeidel,
    /// Every constraint from the same positions, corrections summed per particle, mass split
    /// among a particle's constraints and over-relaxed by --jacobi-relaxation.
    Jacobi,
    /// Gauss–Seidel colour by colour (no two constraints of a colour share a particle): the
    /// projections of a colour are independent and shared among --threads.
    ColouredGaussSeidel,
}

impl From<SolverChoice> for ConstraintSolver {
    fn from(c: SolverChoice) -> ConstraintSolver {
        match c {
            SolverChoice::GaussSeidel => ConstraintSolver::GaussSeidel,
            SolverChoice::Jacobi => ConstraintSolver::Jacobi,
            SolverChoice::ColouredGaussSeidel => ConstraintSolver::ColouredGaussSeidel,
        }
    }
}

impl SolverKnobs {
    /// Sets the knobs given on the command line, leaving the others as they are.
    pub fn apply(&self, control: &mut StepControl) {
        control.substeps = self.substeps.unwrap_or(control.substeps);
        control.constraint_iterations = self.iterations.unwrap_or(control.constraint_iterations);
        control.projective_iterations = self.projective_iterations.unwrap_or(control.projective_iterations);
        control.constraint_solver = self.constraint_solver.map_or(control.constraint_solver, Into::into);
        control.jacobi_relaxation = self.jacobi_relaxation.unwrap_or(control.jacobi_relaxation);
    }
}

/// A step setting the engine refused, named by the flag that set it (exit 2).
pub fn flag_error(e: ControlError) -> CliError {
    let flag = match e.field {
        "constraint_iterations" => "iterations".to_string(),
        field => field.replace('_', "-"),
    };
    CliError::Input(format!("--{flag}: {}", e.problem))
}
