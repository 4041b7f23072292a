//! Global assembly and the Newton solver with an energy line search.
//!
//! Unknowns are deformed positions, not displacements, and each node is free (two unknowns), fixed
//! (none) or sliding on a line `x = base + s·dir` (one unknown `s`). Because the constraint is affine,
//! the reduced energy's Hessian is exactly `Bᵀ K B`: no Lagrange multipliers, no penalty, and the
//! tangent stays symmetric positive definite at stable equilibria, so a sparse Cholesky (faer, with its
//! AMD ordering; symbolic analysis done once per mesh and reused for every Newton step and curvature)
//! both solves and detects instability: a failed factorisation means the tangent lost definiteness.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{MatMut, Side};
use glam::DVec2;

use super::super::material::NeoHookean;
use super::element::{self, ElementGeometry, Formulation, EDOF, NODES};

/// The boundary condition of one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeBc {
    Free,
    Fixed(DVec2),
    /// Constrained to the line `base + s·dir` (`dir` a unit vector), free along it.
    Slide {
        base: DVec2,
        dir: DVec2,
    },
}

impl NodeBc {
    fn unknowns(&self) -> usize {
        match self {
            NodeBc::Free => 2,
            NodeBc::Fixed(_) => 0,
            NodeBc::Slide { .. } => 1,
        }
    }
}

/// Newton controls. Every default is documented where it matters: `tolerance` bounds the last
/// position update relative to `length`, and with quadratic convergence the true error is far below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Converged when the largest position update is below `tolerance · length`.
    pub tolerance: f64,
    /// Length scale of the problem (mm), e.g. the lens thickness.
    pub length: f64,
    pub max_iterations: usize,
    /// Backtracking steps allowed in one line search.
    pub max_line_search: usize,
}

/// Why one Newton solve stopped without an equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepFailure {
    /// A Gauss point has `J <= 0` at the starting configuration.
    Inverted,
    /// The tangent stayed indefinite even with a large diagonal shift.
    Indefinite,
    /// No step along the Newton direction lowers the energy.
    LineSearch,
    /// Newton reached an equilibrium whose tangent is not positive definite (only a shifted tangent
    /// factorises there): the state is unstable, e.g. the compressed front creases.
    Unstable,
    /// `max_iterations` reached; the last update size relative to the length scale.
    NotConverged { update: f64 },
}

/// What one Newton solve cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NewtonStats {
    pub iterations: usize,
    pub line_search_cuts: usize,
    /// Iterations whose tangent needed a diagonal shift to be positive definite.
    pub shifted_iterations: usize,
    /// Largest position update in the last iteration (mm).
    pub last_update: f64,
}

/// A meshed body with fixed boundary-condition kinds, ready for repeated solves.
pub struct Problem {
    pub nodes: Vec<DVec2>,
    pub elements: Vec<[usize; NODES]>,
    geo: Vec<ElementGeometry>,
    material: NeoHookean,
    form: Formulation,
    /// Global unknown indices of each node's (up to two) unknowns.
    dof: Vec<[usize; 2]>,
    ndof: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// CSC index of each diagonal entry.
    diag: Vec<usize>,
    /// Per element, per local pair `(m, n)`: index into the CSC values, `usize::MAX` if not stored.
    slot: Vec<usize>,
    symbolic: SymbolicLlt<usize>,
}

const NONE: usize = usize::MAX;

impl std::fmt::Debug for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem")
            .field("nodes", &self.nodes.len())
            .field("elements", &self.elements.len())
            .field("unknowns", &self.ndof)
            .finish()
    }
}

/// Why a problem cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    #[error("element {0} is degenerate or inverted in the undeformed mesh")]
    Degenerate(usize),
    #[error("the mesh has no unknowns")]
    NoUnknowns,
    #[error("sparse symbolic analysis failed: {0}")]
    Symbolic(String),
}

impl Problem {
    pub fn new(
        nodes: Vec<DVec2>,
        elements: Vec<[usize; NODES]>,
        kinds: &[NodeBc],
        material: NeoHookean,
        form: Formulation,
    ) -> Result<Self, SetupError> {
        let geo = elements
            .iter()
            .enumerate()
            .map(|(e, conn)| ElementGeometry::new(&conn.map(|n| nodes[n])).map_err(|_| SetupError::Degenerate(e)))
            .collect::<Result<Vec<_>, _>>()?;
        let mut dof = vec![[NONE; 2]; nodes.len()];
        let mut ndof = 0;
        for (n, bc) in kinds.iter().enumerate() {
            for k in 0..bc.unknowns() {
                dof[n][k] = ndof;
                ndof += 1;
            }
        }
        if ndof == 0 {
            return Err(SetupError::NoUnknowns);
        }
        // upper-triangle pattern
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); ndof];
        for conn in &elements {
            let loc = local_dofs(&dof, conn);
            for &m in loc.iter().filter(|&&m| m != NONE) {
                for &n in loc.iter().filter(|&&n| n != NONE && n >= m) {
                    cols[n].push(m);
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(ndof + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for c in cols.iter_mut() {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        let mut slot = vec![NONE; elements.len() * EDOF * EDOF];
        for (e, conn) in elements.iter().enumerate() {
            let loc = local_dofs(&dof, conn);
            for (m, &gm) in loc.iter().enumerate() {
                for (n, &gn) in loc.iter().enumerate() {
                    if gm != NONE && gn != NONE && gm <= gn {
                        let rows = &row_idx[col_ptr[gn]..col_ptr[gn + 1]];
                        let k = rows.binary_search(&gm).expect("pattern holds every element pair");
                        slot[e * EDOF * EDOF + m * EDOF + n] = col_ptr[gn] + k;
                    }
                }
            }
        }
        // rows are sorted and the diagonal is the largest row of its upper-triangle column
        let diag: Vec<usize> = (0..ndof).map(|c| col_ptr[c + 1] - 1).collect();
        let sym = SymbolicSparseColMat::new_checked(ndof, ndof, col_ptr.clone(), None, row_idx.clone());
        let symbolic =
            SymbolicLlt::try_new(sym.as_ref(), Side::Upper).map_err(|e| SetupError::Symbolic(format!("{e:?}")))?;
        Ok(Self { nodes, elements, geo, material, form, dof, ndof, col_ptr, row_idx, diag, slot, symbolic })
    }

    pub fn unknowns(&self) -> usize {
        self.ndof
    }

    /// Stored entries of the upper-triangle tangent.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    pub fn material(&self) -> &NeoHookean {
        &self.material
    }

    pub fn formulation(&self) -> Formulation {
        self.form
    }

    /// Undeformed geometry of element `e` (Gauss data).
    pub fn geometry(&self, e: usize) -> &ElementGeometry {
        &self.geo[e]
    }

    fn element_positions(&self, e: usize, x: &[DVec2]) -> [DVec2; NODES] {
        self.elements[e].map(|n| x[n])
    }

    /// Total energy (per unit depth) of the configuration `x`, `None` if any point is inverted.
    pub fn energy(&self, x: &[DVec2]) -> Option<f64> {
        let mut e = 0.0;
        for k in 0..self.elements.len() {
            e += element::energy(&self.material, self.form, &self.geo[k], &self.element_positions(k, x))?;
        }
        Some(e)
    }

    /// Positions from unknowns.
    pub fn positions(&self, bc: &[NodeBc], q: &[f64], x: &mut [DVec2]) {
        for (n, b) in bc.iter().enumerate() {
            x[n] = match *b {
                NodeBc::Free => DVec2::new(q[self.dof[n][0]], q[self.dof[n][1]]),
                NodeBc::Fixed(p) => p,
                NodeBc::Slide { base, dir } => base + dir * q[self.dof[n][0]],
            };
        }
    }

    /// Unknowns closest to positions `x` (projection onto sliding lines).
    pub fn unknowns_of(&self, bc: &[NodeBc], x: &[DVec2]) -> Vec<f64> {
        let mut q = vec![0.0; self.ndof];
        for (n, b) in bc.iter().enumerate() {
            match *b {
                NodeBc::Free => {
                    q[self.dof[n][0]] = x[n].x;
                    q[self.dof[n][1]] = x[n].y;
                }
                NodeBc::Fixed(_) => {}
                NodeBc::Slide { base, dir } => q[self.dof[n][0]] = dir.dot(x[n] - base),
            }
        }
        q
    }

    /// Basis vector of unknown slot `k` of node `n`.
    fn basis(bc: &NodeBc, k: usize) -> DVec2 {
        match (*bc, k) {
            (NodeBc::Slide { dir, .. }, 0) => dir,
            (_, 0) => DVec2::X,
            _ => DVec2::Y,
        }
    }

    /// Energy, reduced residual `Bᵀ∂Π/∂x` and reduced tangent values (CSC upper) at `x`.
    pub fn assemble(&self, bc: &[NodeBc], x: &[DVec2], r: &mut [f64], vals: &mut [f64]) -> Option<f64> {
        r.fill(0.0);
        vals.fill(0.0);
        let (mut re, mut ke) = ([0.0; EDOF], [0.0; EDOF * EDOF]);
        let mut energy = 0.0;
        for (e, conn) in self.elements.iter().enumerate() {
            energy += element::residual_tangent(
                &self.material,
                self.form,
                &self.geo[e],
                &self.element_positions(e, x),
                &mut re,
                &mut ke,
            )?;
            let loc = local_dofs(&self.dof, conn);
            let basis: [DVec2; EDOF] = std::array::from_fn(|m| Self::basis(&bc[conn[m / 2]], m % 2));
            for m in 0..EDOF {
                if loc[m] == NONE {
                    continue;
                }
                let (am, bm) = (m / 2, basis[m]);
                r[loc[m]] += bm.x * re[2 * am] + bm.y * re[2 * am + 1];
                let slots = &self.slot[e * EDOF * EDOF + m * EDOF..e * EDOF * EDOF + (m + 1) * EDOF];
                for n in 0..EDOF {
                    let s = slots[n];
                    if s == NONE {
                        continue;
                    }
                    let (an, bn) = (n / 2, basis[n]);
                    let k00 = ke[(2 * am) * EDOF + 2 * an];
                    let k01 = ke[(2 * am) * EDOF + 2 * an + 1];
                    let k10 = ke[(2 * am + 1) * EDOF + 2 * an];
                    let k11 = ke[(2 * am + 1) * EDOF + 2 * an + 1];
                    vals[s] += bm.x * (k00 * bn.x + k01 * bn.y) + bm.y * (k10 * bn.x + k11 * bn.y);
                }
            }
        }
        Some(energy)
    }

    /// Reduced residual only (for tests and diagnostics).
    pub fn residual(&self, bc: &[NodeBc], x: &[DVec2]) -> Option<Vec<f64>> {
        let mut r = vec![0.0; self.ndof];
        let mut v = vec![0.0; self.row_idx.len()];
        self.assemble(bc, x, &mut r, &mut v)?;
        Some(r)
    }

    /// Dense copy of the reduced tangent (tests only: small meshes).
    pub fn dense_tangent(&self, bc: &[NodeBc], x: &[DVec2]) -> Option<Vec<Vec<f64>>> {
        let mut r = vec![0.0; self.ndof];
        let mut v = vec![0.0; self.row_idx.len()];
        self.assemble(bc, x, &mut r, &mut v)?;
        let mut k = vec![vec![0.0; self.ndof]; self.ndof];
        for c in 0..self.ndof {
            for p in self.col_ptr[c]..self.col_ptr[c + 1] {
                k[self.row_idx[p]][c] = v[p];
                k[c][self.row_idx[p]] = v[p];
            }
        }
        Some(k)
    }

    /// Newton's method with a backtracking energy line search from the start configuration `x`
    /// (its components on fixed nodes are replaced by the prescribed values).
    pub fn solve(&self, bc: &[NodeBc], x: &mut [DVec2], opt: &NewtonOptions) -> Result<NewtonStats, StepFailure> {
        let mut q = self.unknowns_of(bc, x);
        self.positions(bc, &q, x);
        let mut r = vec![0.0; self.ndof];
        let mut vals = vec![0.0; self.row_idx.len()];
        let mut shifted = vals.clone();
        let mut trial = x.to_vec();
        let mut qt = q.clone();
        let mut stats = NewtonStats::default();
        let sym =
            SymbolicSparseColMat::new_checked(self.ndof, self.ndof, self.col_ptr.clone(), None, self.row_idx.clone());
        loop {
            if stats.iterations >= opt.max_iterations {
                return Err(StepFailure::NotConverged { update: stats.last_update / opt.length });
            }
            stats.iterations += 1;
            let e0 = self.assemble(bc, x, &mut r, &mut vals).ok_or(StepFailure::Inverted)?;
            // Newton with Hessian modification: far from equilibrium (e.g. the first iterate after a
            // large predictor, with a singular lens-valley corner) the tangent can be indefinite; a
            // growing diagonal shift then gives a descent direction. Convergence is only declared on
            // an unshifted step, so a converged state always has a positive definite tangent.
            let mut shift = 0.0;
            let llt = loop {
                let mat = SparseColMatRef::new(sym.as_ref(), if shift == 0.0 { &vals } else { &shifted });
                match Llt::try_new_with_symbolic(self.symbolic.clone(), mat, Side::Upper) {
                    Ok(l) => break l,
                    Err(_) if shift < 1e6 => {
                        shift = if shift == 0.0 { 1e-6 } else { shift * 10.0 };
                        shifted.copy_from_slice(&vals);
                        for &d in &self.diag {
                            shifted[d] += shift * vals[d].abs();
                        }
                    }
                    Err(_) => return Err(StepFailure::Indefinite),
                }
            };
            if shift > 0.0 {
                stats.shifted_iterations += 1;
            }
            let mut dq: Vec<f64> = r.iter().map(|v| -v).collect();
            llt.solve_in_place(MatMut::from_column_major_slice_mut(&mut dq, self.ndof, 1));
            if dq.iter().any(|v| !v.is_finite()) {
                return Err(StepFailure::Indefinite);
            }
            // largest position change: slide unknowns are distances along unit vectors, so the
            // unknown vector's ∞-norm is the position update's
            let update = dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            stats.last_update = update;
            let slope: f64 = r.iter().zip(&dq).map(|(a, b)| a * b).sum();
            // energy line search: backtrack until the energy is finite and decreases (Armijo), with a
            // round-off allowance because near convergence the decrease is below the energy's ulp
            let slack = 1e-12 * e0.abs().max(f64::MIN_POSITIVE);
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..=opt.max_line_search {
                for ((t, a), d) in qt.iter_mut().zip(&q).zip(&dq) {
                    *t = a + alpha * d;
                }
                self.positions(bc, &qt, &mut trial);
                match self.energy(&trial) {
                    Some(e) if e <= e0 + 1e-4 * alpha * slope + slack => {
                        accepted = true;
                        break;
                    }
                    Some(e) => {
                        // minimiser of the quadratic through e0, slope and e(alpha), kept in [0.1, 0.5]·alpha
                        let a2 = -slope * alpha * alpha / (2.0 * (e - e0 - slope * alpha));
                        alpha = a2.clamp(0.1 * alpha, 0.5 * alpha);
                    }
                    None => alpha *= 0.5,
                }
                stats.line_search_cuts += 1;
            }
            if !accepted {
                return Err(StepFailure::LineSearch);
            }
            std::mem::swap(&mut q, &mut qt);
            x.copy_from_slice(&trial);
            if alpha == 1.0 && update <= opt.tolerance * opt.length {
                if shift == 0.0 {
                    return Ok(stats);
                }
                return Err(StepFailure::Unstable);
            }
        }
    }
}

fn local_dofs(dof: &[[usize; 2]], conn: &[usize; NODES]) -> [usize; EDOF] {
    std::array::from_fn(|m| dof[conn[m / 2]][m % 2])
}
