//! Plane-strain, total-Lagrangian, nearly incompressible neo-Hookean FEM of the bent lens array.
//!
//! The cross-section in the bending plane (the lens's `y = 0` slice, which contains every other slice,
//! since the front surface is highest there) is meshed with structured Q9 elements whose top nodes lie
//! on the exact front profile. Boundary conditions: base bonded to the inextensible sheet (base node
//! `(x, 0)` goes to the arc point at arc length `x`), and either
//! - **unit cell**: side faces sliding on the radial lines through the centre of curvature (the
//!   periodic, interior-lens condition), or
//! - **strip**: a `lenses`-wide strip with free lateral faces, so edge lenses can be compared with
//!   interior ones.
//!
//! The curvature is applied in load steps on `κ` with a Rivlin-flexure predictor; a step whose Newton
//! solve meets an inverted element (`J <= 0`), an indefinite tangent, a failed line search or too many
//! iterations is halved and retried, up to `max_halvings` times, after which the solve reports where it
//! stopped and why instead of returning anything non-finite. Both sides of `κ` (convex and concave) go
//! through the same path; `κ = 0` is the undeformed state and costs one Newton iteration.

pub mod element;
pub mod field;
pub mod mesh;
pub mod solve;

use glam::DVec2;
use std::sync::Arc;

pub use element::Formulation;
pub use field::{fit_circle, fit_circle_through, CircleFit, FemField};
pub use mesh::Mesh;
pub use solve::{NewtonOptions, NewtonStats, NodeBc, Problem, SetupError, StepFailure};

use super::analytic::{sinc, RivlinFlexure};
use super::material::NeoHookean;
use super::{check_kappa_t, DeformationModel, DeformedCell, MechanicsError, Neighbours, PlaneMap};
use crate::geometry::cell::LensCell;

/// How the first trial configuration of a load step is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Predictor {
    /// Add the increment of Rivlin's incompressible flexure field to every node (close to the answer
    /// for `ν` near 0.5, so most curvatures take one load step).
    #[default]
    Rivlin,
    /// Move only the prescribed nodes (the textbook predictor; large steps invert the base row, which
    /// exercises step halving).
    BoundaryOnly,
}

/// Discretisation and solver controls. The mesh sizes are the accuracy parameter; see
/// [`FemOptions::for_accuracy`] for the measured error they buy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FemOptions {
    pub formulation: Formulation,
    /// Elements across one lens pitch.
    pub elements_x: usize,
    /// Elements through the thickness.
    pub elements_z: usize,
    /// Mesh grading exponent toward the lens-valley corners (1 = uniform; see [`mesh::graded_both`]).
    pub grading: f64,
    /// Newton stops when the largest position update is below `tolerance · T`.
    pub tolerance: f64,
    pub max_iterations: usize,
    pub max_line_search: usize,
    /// Largest load step, in `κT`.
    pub max_step_kappa_t: f64,
    /// How many times a failing step may be halved (in total) before the solve gives up.
    pub max_halvings: usize,
    pub predictor: Predictor,
}

impl Default for FemOptions {
    fn default() -> Self {
        Self::for_accuracy(1e-4)
    }
}

impl FemOptions {
    /// The cheapest mesh whose `R'` and `T'` error at `κT = 0.085` was measured below `rel` for the
    /// paper's cell (`benches/mechanics.rs` prints the convergence table this is read from; the
    /// error is relative to a Richardson-extrapolated reference).
    pub fn for_accuracy(rel: f64) -> Self {
        // (relative error bound, elements across = through) with grading 2 — from the measured table
        const LADDER: [(f64, usize); 4] = [(1e-3, 6), (3e-4, 8), (1e-4, 12), (1e-5, 32)];
        let (_, n) = LADDER.iter().copied().find(|l| l.0 <= rel).unwrap_or(LADDER[LADDER.len() - 1]);
        let (nx, nz) = (n, n);
        Self {
            formulation: Formulation::Q9P1,
            elements_x: nx,
            elements_z: nz,
            grading: 2.0,
            tolerance: 1e-10,
            max_iterations: 25,
            max_line_search: 30,
            max_step_kappa_t: 0.1,
            max_halvings: 10,
            predictor: Predictor::Rivlin,
        }
    }

    fn check(&self) -> Result<(), MechanicsError> {
        let bad = |what: &str| Err(MechanicsError::InvalidOptions(what.to_string()));
        if self.elements_x == 0 || self.elements_z == 0 {
            return bad("mesh needs at least one element in each direction");
        }
        if !(self.grading >= 1.0 && self.grading <= 4.0) {
            return bad("mesh grading exponent must be in [1, 4]");
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad("newton tolerance must be finite and positive");
        }
        if !(self.max_step_kappa_t > 0.0 && self.max_step_kappa_t.is_finite()) {
            return bad("largest load step must be finite and positive");
        }
        if self.max_iterations == 0 {
            return bad("newton needs at least one iteration");
        }
        Ok(())
    }
}

/// Lateral boundary condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sides {
    /// Slide on the radial lines through the centre of curvature (unit cell of an infinite array).
    Radial,
    /// Traction free (the array's outer faces).
    Free,
}

/// Base point at arc length `x` on the sheet bent to curvature `κ` (module frame), exact at `κ = 0`.
pub fn base_point(kappa: f64, x: f64) -> DVec2 {
    let half = 0.5 * kappa * x;
    DVec2::new(x * sinc(kappa * x), -x * half.sin() * sinc(half))
}

/// Unit outward normal of the bent base at arc length `x`.
pub fn base_normal(kappa: f64, x: f64) -> DVec2 {
    let (s, c) = (kappa * x).sin_cos();
    DVec2::new(s, c)
}

/// What a bending solve cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveStats {
    pub unknowns: usize,
    /// Accepted load steps.
    pub steps: usize,
    /// Load steps that failed and were halved.
    pub halvings: usize,
    pub newton_iterations: usize,
    pub line_search_cuts: usize,
    pub shifted_iterations: usize,
}

/// A meshed bending problem, set up once (mesh, Gauss data, sparsity, symbolic factorisation) and
/// solvable for any curvature.
#[derive(Debug)]
pub struct BendingProblem {
    mesh: Arc<Mesh>,
    problem: Problem,
    sides: Sides,
    thickness: f64,
    pitch: f64,
    /// Lens centres in mesh coordinates.
    centres: Vec<f64>,
    options: FemOptions,
}

impl BendingProblem {
    /// A mesh with its sides' condition. `thickness` is the length scale of the tolerances, `pitch` and
    /// `centres` say where the lenses are (one per pitch).
    pub fn new(
        mesh: Mesh,
        sides: Sides,
        thickness: f64,
        pitch: f64,
        centres: Vec<f64>,
        material: NeoHookean,
        options: FemOptions,
    ) -> Result<Self, MechanicsError> {
        options.check()?;
        let kinds = bcs(&mesh, sides, 0.0);
        let problem = Problem::new(mesh.nodes.clone(), mesh.elements.clone(), &kinds, material, options.formulation)?;
        Ok(Self { mesh: Arc::new(mesh), problem, sides, thickness, pitch, centres, options })
    }

    /// One lens, sides sliding on radial lines.
    pub fn unit_cell(cell: &LensCell, material: NeoHookean, options: FemOptions) -> Result<Self, MechanicsError> {
        options.check()?;
        let w = cell.pitch();
        let xb = mesh::graded_both(-0.5 * w, 0.5 * w, options.elements_x, options.grading);
        let sb = mesh::graded_top(options.elements_z, options.grading);
        let c = *cell;
        let m = Mesh::new(xb, sb, move |x| c.front_z(x, 0.0));
        Self::new(m, Sides::Radial, cell.thickness(), w, vec![0.0], material, options)
    }

    /// `lenses` lenses side by side along the bending direction, lateral faces free.
    pub fn strip(
        cell: &LensCell,
        lenses: usize,
        material: NeoHookean,
        options: FemOptions,
    ) -> Result<Self, MechanicsError> {
        options.check()?;
        if lenses == 0 {
            return Err(MechanicsError::InvalidOptions("a strip needs at least one lens".into()));
        }
        let w = cell.pitch();
        let first = -0.5 * w * (lenses as f64 - 1.0);
        let centres: Vec<f64> = (0..lenses).map(|k| first + w * k as f64).collect();
        let mut xb = Vec::with_capacity(lenses * options.elements_x + 1);
        for (k, &c) in centres.iter().enumerate() {
            let seg = mesh::graded_both(c - 0.5 * w, c + 0.5 * w, options.elements_x, options.grading);
            xb.extend_from_slice(if k == 0 { &seg[..] } else { &seg[1..] });
        }
        let sb = mesh::graded_top(options.elements_z, options.grading);
        let c = *cell;
        let n = lenses as f64;
        let profile = move |x: f64| {
            let k = ((x - first) / w).round().clamp(0.0, n - 1.0);
            c.front_z(x - (first + w * k), 0.0)
        };
        Self::new(Mesh::new(xb, sb, profile), Sides::Free, cell.thickness(), w, centres, material, options)
    }

    /// A flat slab `width × thickness` with radial sliding sides: the FEM image of the 1-D reference.
    pub fn flat_slab(
        width: f64,
        thickness: f64,
        material: NeoHookean,
        options: FemOptions,
    ) -> Result<Self, MechanicsError> {
        options.check()?;
        let xb = mesh::uniform(-0.5 * width, 0.5 * width, options.elements_x);
        let sb = mesh::uniform(0.0, 1.0, options.elements_z);
        Self::new(Mesh::new(xb, sb, move |_| thickness), Sides::Radial, thickness, width, vec![0.0], material, options)
    }

    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    pub fn options(&self) -> &FemOptions {
        &self.options
    }

    /// Boundary conditions at curvature `κ`.
    pub fn boundary_conditions(&self, kappa: f64) -> Vec<NodeBc> {
        bcs(&self.mesh, self.sides, kappa)
    }

    /// Solve for base curvature `kappa` (1/mm) by load stepping from the flat state.
    pub fn solve(&self, kappa: f64) -> Result<BentState, MechanicsError> {
        check_kappa_t(kappa * self.thickness)?;
        let opt = &self.options;
        let newton = NewtonOptions {
            tolerance: opt.tolerance,
            length: self.thickness,
            max_iterations: opt.max_iterations,
            max_line_search: opt.max_line_search,
        };
        let x0 = &self.mesh.nodes;
        let mut x = x0.clone();
        let mut stats = SolveStats { unknowns: self.problem.unknowns(), ..Default::default() };
        let max_step = opt.max_step_kappa_t / self.thickness;
        let mut done = 0.0f64;
        let mut step = max_step.min(kappa.abs());
        let mut trial = x.clone();
        // κ = 0 still runs one Newton solve, which verifies the undeformed state is an equilibrium
        let mut first = true;
        while first || done != kappa {
            first = false;
            let next = if (kappa - done).abs() <= step { kappa } else { done + step * kappa.signum() };
            trial.copy_from_slice(&x);
            if opt.predictor == Predictor::Rivlin && next != done {
                let (old, new) = (RivlinFlexure { kappa: done }, RivlinFlexure { kappa: next });
                for (t, p) in trial.iter_mut().zip(x0) {
                    *t += new.map(*p) - old.map(*p);
                }
            }
            let bc = bcs(&self.mesh, self.sides, next);
            match self.problem.solve(&bc, &mut trial, &newton) {
                Ok(s) => {
                    stats.steps += 1;
                    stats.newton_iterations += s.iterations;
                    stats.line_search_cuts += s.line_search_cuts;
                    stats.shifted_iterations += s.shifted_iterations;
                    std::mem::swap(&mut x, &mut trial);
                    done = next;
                    step = (2.0 * step).min(max_step);
                }
                Err(why) => {
                    stats.halvings += 1;
                    if stats.halvings > opt.max_halvings {
                        return Err(MechanicsError::Diverged {
                            kappa_t: kappa * self.thickness,
                            reached_kappa_t: done * self.thickness,
                            halvings: opt.max_halvings,
                            reason: describe(why),
                        });
                    }
                    step *= 0.5;
                }
            }
        }
        if self.sides == Sides::Radial && kappa != 0.0 && folded(&self.mesh, &x, kappa) {
            return Err(MechanicsError::Folded { kappa_t: kappa * self.thickness });
        }
        Ok(BentState {
            kappa,
            mesh: self.mesh.clone(),
            element_x: Arc::new(FemField::element_nodes(&self.mesh, &x)),
            x: Arc::new(x),
            stats,
            centres: self.centres.clone(),
            pitch: self.pitch,
            thickness: self.thickness,
            sides: self.sides,
        })
    }
}

/// Whether a unit cell's material crossed the radial lines its sides slide on: the valleys folded onto
/// the neighbours' flanks, which the FEM (no contact) lets them do. Every node's angle about the centre
/// of curvature must lie between the two sides' (the sides' nodes are on them by construction).
fn folded(mesh: &Mesh, x: &[DVec2], kappa: f64) -> bool {
    let (ncol, nrow) = mesh.grid();
    let c = DVec2::new(0.0, -1.0 / kappa);
    let reference = x[mesh.node(ncol / 2, nrow - 1)] - c;
    let angle = |p: DVec2| {
        let d = p - c;
        reference.perp_dot(d).atan2(reference.dot(d))
    };
    (0..nrow).any(|j| {
        let (a, b) = (angle(x[mesh.node(0, j)]), angle(x[mesh.node(ncol - 1, j)]));
        let (lo, hi) = (a.min(b), a.max(b));
        let slack = 1e-12 * (hi - lo);
        (1..ncol - 1).any(|i| {
            let t = angle(x[mesh.node(i, j)]);
            t < lo - slack || t > hi + slack
        })
    })
}

fn boundary(mesh: &Mesh) -> Vec<usize> {
    let (ncol, nrow) = mesh.grid();
    let mut b: Vec<usize> = (0..ncol).map(|i| mesh.node(i, 0)).collect();
    b.extend((1..nrow).map(|j| mesh.node(ncol - 1, j)));
    b.extend((0..ncol - 1).rev().map(|i| mesh.node(i, nrow - 1)));
    b.extend((0..nrow - 1).rev().map(|j| mesh.node(0, j)));
    b
}

fn describe(why: StepFailure) -> String {
    match why {
        StepFailure::Inverted => "an element inverted (J <= 0)".into(),
        StepFailure::Indefinite => {
            "the tangent lost positive definiteness (unstable state, e.g. surface wrinkling)".into()
        }
        StepFailure::LineSearch => "the energy line search found no decrease".into(),
        StepFailure::Unstable => {
            "the equilibrium lost stability: its tangent is indefinite (the compressed front wrinkles or creases)"
                .into()
        }
        StepFailure::NotConverged { update } => {
            format!("newton did not converge (last update {update:.3e} of the thickness)")
        }
    }
}

fn bcs(mesh: &Mesh, sides: Sides, kappa: f64) -> Vec<NodeBc> {
    let (ncol, _) = mesh.grid();
    mesh.nodes
        .iter()
        .enumerate()
        .map(|(n, p)| {
            let (i, j) = (n % ncol, n / ncol);
            if j == 0 {
                NodeBc::Fixed(base_point(kappa, p.x))
            } else if sides == Sides::Radial && (i == 0 || i == ncol - 1) {
                NodeBc::Slide { base: base_point(kappa, p.x), dir: base_normal(kappa, p.x) }
            } else {
                NodeBc::Free
            }
        })
        .collect()
}

/// One lens of a solved state, in its own frame.
#[derive(Debug, Clone)]
pub struct LensResult {
    pub index: usize,
    /// Lens centre along the undeformed base (mm, mesh coordinates).
    pub centre_x: f64,
    /// The deformation handed to the optics: `apex` is the image of the material apex and `r_prime`
    /// the least-squares circle through it with its centre on the radial line through it (the sphere
    /// the tracer rebuilds from `(apex, R')`), see [`LensResult::sphere`].
    pub deformed: DeformedCell,
    /// That constrained fit (centre, radius, rms distance of the profile from it).
    pub sphere: CircleFit,
    /// Unconstrained least-squares circle fit of the deformed `y = 0` front profile, lens frame.
    pub fit: CircleFit,
    /// Appendix B's circle measured on the FEM: through the apex and the two cell-edge points.
    pub r_prime_chord: f64,
}

/// A solved bending state.
#[derive(Debug, Clone)]
pub struct BentState {
    pub kappa: f64,
    mesh: Arc<Mesh>,
    x: Arc<Vec<DVec2>>,
    /// `x` gathered per element ([`FemField::element_nodes`]), shared by every lens's field.
    element_x: Arc<Vec<[DVec2; element::NODES]>>,
    pub stats: SolveStats,
    centres: Vec<f64>,
    pitch: f64,
    thickness: f64,
    sides: Sides,
}

impl BentState {
    /// Deformed node positions (mesh frame).
    pub fn positions(&self) -> &[DVec2] {
        &self.x
    }

    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    pub fn lens_count(&self) -> usize {
        self.centres.len()
    }

    /// Closed boundary of the deformed cross-section through the boundary nodes (base left to right,
    /// right face up, front right to left, left face down, closed by repeating the first point), mesh
    /// frame: the paper's Fig 7 outline.
    pub fn outline(&self) -> Vec<DVec2> {
        boundary(&self.mesh).into_iter().map(|n| self.x[n]).collect()
    }

    /// The same boundary undeformed.
    pub fn undeformed_outline(&self) -> Vec<DVec2> {
        boundary(&self.mesh).into_iter().map(|n| self.mesh.nodes[n]).collect()
    }

    /// Deformed `y = 0` front profile of lens `i` in its own frame at `samples + 1` points evenly spaced
    /// in undeformed `x` across the cell.
    pub fn profile(&self, cell: &LensCell, i: usize, samples: usize) -> Vec<DVec2> {
        let f = self.field(i);
        let w = self.pitch;
        let n = samples.max(1);
        (0..=n)
            .map(|k| {
                let x = -0.5 * w + w * k as f64 / n as f64;
                f.map(DVec2::new(x, cell.front_z(x, 0.0)))
            })
            .collect()
    }

    /// The field seen from lens `i`'s frame.
    pub fn field(&self, i: usize) -> FemField {
        let c = self.centres[i];
        let n = base_normal(self.kappa, c);
        let periodic = (self.sides == Sides::Radial).then_some((self.pitch, self.kappa));
        FemField::new(
            self.mesh.clone(),
            self.element_x.clone(),
            c,
            base_point(self.kappa, c),
            DVec2::new(n.y, -n.x),
            periodic,
        )
    }

    /// Lens `i` measured: apex, `T'`, fitted `R'`, chord `R'`.
    pub fn lens(&self, cell: &LensCell, i: usize) -> Result<LensResult, MechanicsError> {
        let field = self.field(i);
        let w = self.pitch;
        let apex = field.map(DVec2::new(0.0, self.thickness));
        // 5-point Gauss–Legendre per element column along the profile: the fit is then the continuous
        // least-squares fit over the cell, independent of any sampling choice
        const GL: [(f64, f64); 5] = [
            (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
            (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (0.0, 0.568_888_888_888_888_9),
            (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        ];
        let c = self.centres[i];
        let mut pts = Vec::new();
        for win in self.mesh.xb.windows(2) {
            let (a, b) = (win[0] - c, win[1] - c);
            if a < -0.5 * w - 1e-9 || b > 0.5 * w + 1e-9 {
                continue;
            }
            for (t, wt) in GL {
                let x = 0.5 * (a + b) + 0.5 * (b - a) * t;
                pts.push((field.map(DVec2::new(x, cell.front_z(x, 0.0))), wt * 0.5 * (b - a)));
            }
        }
        let fail = || MechanicsError::InvalidOptions("deformed front profile is degenerate".into());
        let fit = fit_circle(&pts).ok_or_else(fail)?;
        // the radial line through the apex: direction ∝ apex − o with o = (0, −1/κ), exact at κ = 0
        let axis = DVec2::new(self.kappa * apex.x, 1.0 + self.kappa * apex.y).normalize();
        let sphere = fit_circle_through(&pts, apex, axis, fit.radius).ok_or_else(fail)?;
        let edge = |x: f64| field.map(DVec2::new(x, cell.front_z(x, 0.0)));
        let (pl, pr) = (edge(-0.5 * w), edge(0.5 * w));
        let chord = pr - pl;
        let a1 = 0.5 * chord.length();
        let b1 = chord.perp_dot(apex - pl).abs() / chord.length();
        let r_prime_chord = (a1 * a1 + b1 * b1) / (2.0 * b1);
        let values = [apex.x, apex.y, fit.radius, sphere.radius, r_prime_chord];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(fail());
        }
        Ok(LensResult {
            index: i,
            centre_x: c,
            deformed: DeformedCell {
                kappa: self.kappa,
                t_prime: apex.y,
                r_prime: sphere.radius,
                apex,
                map: Arc::new(field),
                neighbours: match self.sides {
                    Sides::Radial => Neighbours::default(),
                    Sides::Free => Neighbours {
                        before: Some(i as u32),
                        after: Some((self.centres.len() - 1 - i) as u32),
                        maps: Some(
                            (0..self.centres.len()).map(|j| Arc::new(self.field(j)) as Arc<dyn PlaneMap>).collect(),
                        ),
                    },
                },
            },
            sphere,
            fit,
            r_prime_chord,
        })
    }
}

/// The last set-up problem of a model, keyed by its cell: the tracer asks one model for many
/// curvatures of the same cell, and the mesh, Gauss data and symbolic factorisation do not change.
#[derive(Debug, Default)]
struct SetupCache(std::sync::Mutex<Option<(LensCell, Arc<BendingProblem>)>>);

impl SetupCache {
    fn get(
        &self,
        cell: &LensCell,
        make: impl FnOnce() -> Result<BendingProblem, MechanicsError>,
    ) -> Result<Arc<BendingProblem>, MechanicsError> {
        // a poisoned lock only means another thread panicked mid-insert: the cache is then rebuilt
        let mut slot = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((c, p)) = slot.as_ref() {
            if c == cell {
                return Ok(p.clone());
            }
        }
        let p = Arc::new(make()?);
        *slot = Some((*cell, p.clone()));
        Ok(p)
    }
}

/// The FEM unit cell as a [`DeformationModel`] (`fem-cell`).
#[derive(Debug)]
pub struct FemCell {
    material: NeoHookean,
    options: FemOptions,
    cache: SetupCache,
}

impl FemCell {
    pub fn new(material: NeoHookean, options: FemOptions) -> Self {
        Self { material, options, cache: SetupCache::default() }
    }

    /// The full solved state (every node, solver statistics) rather than just the lens.
    pub fn solve(&self, cell: &LensCell, kappa: f64) -> Result<BentState, MechanicsError> {
        check_kappa_t(kappa * cell.thickness())?;
        self.cache.get(cell, || BendingProblem::unit_cell(cell, self.material, self.options))?.solve(kappa)
    }
}

impl DeformationModel for FemCell {
    fn name(&self) -> &'static str {
        "fem-cell"
    }

    fn deform(&self, cell: &LensCell, kappa: f64) -> Result<DeformedCell, MechanicsError> {
        Ok(self.solve(cell, kappa)?.lens(cell, 0)?.deformed)
    }
}

/// The FEM strip as a [`DeformationModel`] (`fem-strip`); `deform` reports the centre lens (the one
/// the paper traced), [`FemStrip::solve`] gives the whole strip.
#[derive(Debug)]
pub struct FemStrip {
    material: NeoHookean,
    options: FemOptions,
    lenses: usize,
    cache: SetupCache,
}

impl FemStrip {
    pub fn new(material: NeoHookean, options: FemOptions, lenses: usize) -> Self {
        Self { material, options, lenses, cache: SetupCache::default() }
    }

    pub fn lenses(&self) -> usize {
        self.lenses
    }

    pub fn solve(&self, cell: &LensCell, kappa: f64) -> Result<BentState, MechanicsError> {
        check_kappa_t(kappa * cell.thickness())?;
        self.cache.get(cell, || BendingProblem::strip(cell, self.lenses, self.material, self.options))?.solve(kappa)
    }
}

impl DeformationModel for FemStrip {
    fn name(&self) -> &'static str {
        "fem-strip"
    }

    fn deform(&self, cell: &LensCell, kappa: f64) -> Result<DeformedCell, MechanicsError> {
        Ok(self.solve(cell, kappa)?.lens(cell, self.lenses / 2)?.deformed)
    }
}
