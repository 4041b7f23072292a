//! A minimal exact boundary representation: analytic curves and surfaces, shared edges, loops.
//!
//! Only what lens arrays and molds need (lines, circles, planes, spheres, cylinders), so that every
//! face writes to STEP as its analytic entity and every edge is stored once and used by exactly two
//! faces in opposite directions. Hand-written rather than truck-topology: truck-stepio 0.3 cannot
//! write this model as valid AP214 (schema ISO-10303-042, FACE_SURFACE instead of ADVANCED_FACE,
//! a wall-clock header), and we need exact face/edge indices for the structured tessellator.

use glam::DVec3;

/// An unbounded analytic curve; edges trim it between their two vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curve {
    /// The line through `origin` along unit `dir`; edges run in `dir`'s sense.
    Line { origin: DVec3, dir: DVec3 },
    /// Circle of `radius` about `centre` in the plane normal to unit `axis`; edges run
    /// counter-clockwise about `axis`. `ref_dir` (unit, ⟂ axis) is parameter 0: set it at the
    /// edge's start so no edge crosses the parameter seam.
    Circle { centre: DVec3, axis: DVec3, ref_dir: DVec3, radius: f64 },
}

/// An unbounded analytic surface with a local frame (`axis`, `ref_dir`), as STEP writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaceSurface {
    /// Plane through `origin` with unit `normal`.
    Plane { origin: DVec3, normal: DVec3, ref_dir: DVec3 },
    /// Sphere; `axis` is its pole axis and `ref_dir` its seam meridian — both are chosen to keep poles
    /// and seam off the face (readers and tessellators misbehave there).
    Sphere { centre: DVec3, radius: f64, axis: DVec3, ref_dir: DVec3 },
    /// Cylinder of `radius` about the line through `origin` along `axis`.
    Cylinder { origin: DVec3, axis: DVec3, ref_dir: DVec3, radius: f64 },
}

impl FaceSurface {
    /// Signed distance of `p` from the surface along the surface's natural normal (outward for
    /// spheres and cylinders, `normal` for planes).
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        match *self {
            FaceSurface::Plane { origin, normal, .. } => (p - origin).dot(normal),
            FaceSurface::Sphere { centre, radius, .. } => (p - centre).length() - radius,
            FaceSurface::Cylinder { origin, axis, radius, .. } => {
                let d = p - origin;
                (d - axis * d.dot(axis)).length() - radius
            }
        }
    }
}

/// An edge: a curve trimmed from vertex `start` to vertex `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub start: u32,
    pub end: u32,
    pub curve: Curve,
}

/// One use of an edge in a loop: `forward` = traversed from its start to its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeUse {
    pub edge: u32,
    pub forward: bool,
}

/// A face: a surface bounded by loops (the first is the outer one). Loops run counter-clockwise
/// seen from outside the solid. `same_sense` tells whether the solid's outward normal is the
/// surface's natural normal (false for the concave dimples of a mold).
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    pub surface: FaceSurface,
    pub same_sense: bool,
    pub loops: Vec<Vec<EdgeUse>>,
}

/// A closed solid bounded by one shell.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Solid {
    pub vertices: Vec<DVec3>,
    pub edges: Vec<Edge>,
    pub faces: Vec<Face>,
}

/// Why a solid is not a valid closed B-rep.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BrepError {
    #[error("edge {edge} is used {uses} times (forward {forward}, reversed {reversed}); a closed shell uses each edge once each way")]
    EdgeUses { edge: u32, uses: usize, forward: usize, reversed: usize },
    #[error(
        "face {face} loop {lp} is not connected: edge use {at} ends at vertex {end} but the next starts at {next}"
    )]
    OpenLoop { face: usize, lp: usize, at: usize, end: u32, next: u32 },
    #[error("vertex {vertex} of edge {edge} is {distance} mm off its curve")]
    VertexOffCurve { edge: u32, vertex: u32, distance: f64 },
    #[error("vertex {vertex} of face {face} is {distance} mm off its surface")]
    VertexOffSurface { face: usize, vertex: u32, distance: f64 },
}

impl Curve {
    /// Distance of `p` from the (unbounded) curve.
    pub fn distance(&self, p: DVec3) -> f64 {
        match *self {
            Curve::Line { origin, dir } => {
                let d = p - origin;
                (d - dir * d.dot(dir)).length()
            }
            Curve::Circle { centre, axis, radius, .. } => {
                let d = p - centre;
                let h = d.dot(axis);
                let radial = (d - axis * h).length() - radius;
                (h * h + radial * radial).sqrt()
            }
        }
    }
}

impl Solid {
    pub fn add_vertex(&mut self, p: DVec3) -> u32 {
        self.vertices.push(p);
        (self.vertices.len() - 1) as u32
    }

    pub fn add_edge(&mut self, start: u32, end: u32, curve: Curve) -> u32 {
        self.edges.push(Edge { start, end, curve });
        (self.edges.len() - 1) as u32
    }

    /// A straight edge between two existing vertices.
    pub fn add_line(&mut self, start: u32, end: u32) -> u32 {
        let (a, b) = (self.vertices[start as usize], self.vertices[end as usize]);
        self.add_edge(start, end, Curve::Line { origin: a, dir: (b - a).normalize() })
    }

    /// A circular arc from `start` to `end`, counter-clockwise about `axis`, about `centre`.
    pub fn add_arc(&mut self, start: u32, end: u32, centre: DVec3, axis: DVec3) -> u32 {
        let a = self.vertices[start as usize];
        let radius = (a - centre).length();
        let ref_dir = (a - centre) / radius;
        self.add_edge(start, end, Curve::Circle { centre, axis, ref_dir, radius })
    }

    fn use_start(&self, u: EdgeUse) -> u32 {
        let e = &self.edges[u.edge as usize];
        if u.forward {
            e.start
        } else {
            e.end
        }
    }

    fn use_end(&self, u: EdgeUse) -> u32 {
        let e = &self.edges[u.edge as usize];
        if u.forward {
            e.end
        } else {
            e.start
        }
    }

    /// Topological and geometric self-check, `tol` in mm: loops connected, every edge used exactly
    /// once forward and once reversed (a closed, orientable shell), every vertex on its curves and
    /// surfaces. The outside judge is OpenCASCADE (tests); this catches builder bugs early.
    pub fn check(&self, tol: f64) -> Result<(), BrepError> {
        let mut fwd = vec![0usize; self.edges.len()];
        let mut rev = vec![0usize; self.edges.len()];
        for (fi, face) in self.faces.iter().enumerate() {
            for (li, lp) in face.loops.iter().enumerate() {
                for (k, &u) in lp.iter().enumerate() {
                    if u.forward {
                        fwd[u.edge as usize] += 1
                    } else {
                        rev[u.edge as usize] += 1
                    }
                    let next = lp[(k + 1) % lp.len()];
                    let (end, start) = (self.use_end(u), self.use_start(next));
                    if end != start {
                        return Err(BrepError::OpenLoop { face: fi, lp: li, at: k, end, next: start });
                    }
                    let v = self.use_start(u);
                    let d = face.surface.signed_distance(self.vertices[v as usize]).abs();
                    if d > tol {
                        return Err(BrepError::VertexOffSurface { face: fi, vertex: v, distance: d });
                    }
                }
            }
        }
        for (i, e) in self.edges.iter().enumerate() {
            if fwd[i] != 1 || rev[i] != 1 {
                return Err(BrepError::EdgeUses {
                    edge: i as u32,
                    uses: fwd[i] + rev[i],
                    forward: fwd[i],
                    reversed: rev[i],
                });
            }
            for v in [e.start, e.end] {
                let d = e.curve.distance(self.vertices[v as usize]);
                if d > tol {
                    return Err(BrepError::VertexOffCurve { edge: i as u32, vertex: v, distance: d });
                }
            }
        }
        Ok(())
    }

    /// Count of faces whose surface is a sphere.
    pub fn sphere_faces(&self) -> usize {
        self.faces.iter().filter(|f| matches!(f.surface, FaceSurface::Sphere { .. })).count()
    }
}
