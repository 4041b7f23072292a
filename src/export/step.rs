//! STEP AP214 (ISO 10303-21 file, AUTOMOTIVE_DESIGN schema) writer for one [`Solid`] as a
//! MANIFOLD_SOLID_BREP of ADVANCED_FACEs on analytic surfaces (PLANE, SPHERICAL_SURFACE,
//! CYLINDRICAL_SURFACE) bounded by LINE and CIRCLE edges, in millimetres.
//!
//! Hand-written because truck-stepio 0.3 writes schema `ISO-10303-042`, FACE_SURFACE instead of
//! ADVANCED_FACE and a wall-clock timestamp; OpenCASCADE reads those with warnings. Deterministic:
//! entities in a fixed order, one float formatter, timestamp from `SOURCE_DATE_EPOCH` or the epoch.

use std::fmt::Write as _;
use std::io::{self, Write};

use glam::DVec3;

use crate::geometry::brep::{Curve, FaceSurface, Solid};

/// Header fields of a STEP file.
#[derive(Debug, Clone)]
pub struct StepMeta<'a> {
    /// Product name (also the FILE_NAME name).
    pub name: &'a str,
    pub description: &'a str,
    /// ISO 8601 time stamp written in FILE_NAME; callers pass a fixed value for reproducible files.
    pub timestamp: &'a str,
}

/// A STEP REAL: shortest round-trip decimal, always with a decimal point, `-0` folded to `0`.
pub fn real(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let mut s = format!("{v}");
    if !s.contains('.') && !s.contains('e') && !s.contains("inf") && !s.contains("NaN") {
        s.push('.');
    }
    s
}

struct Writer {
    out: String,
    next: usize,
}

impl Writer {
    fn add(&mut self, body: std::fmt::Arguments) -> usize {
        let id = self.next;
        self.next += 1;
        let _ = writeln!(self.out, "#{id}={body};");
        id
    }
    fn point(&mut self, p: DVec3) -> usize {
        self.add(format_args!("CARTESIAN_POINT('',({},{},{}))", real(p.x), real(p.y), real(p.z)))
    }
    fn dir(&mut self, d: DVec3) -> usize {
        self.add(format_args!("DIRECTION('',({},{},{}))", real(d.x), real(d.y), real(d.z)))
    }
    fn placement(&mut self, origin: DVec3, axis: DVec3, ref_dir: DVec3) -> usize {
        let (p, a, r) = (self.point(origin), self.dir(axis), self.dir(ref_dir));
        self.add(format_args!("AXIS2_PLACEMENT_3D('',#{p},#{a},#{r})"))
    }
    fn curve(&mut self, c: &Curve, length: f64) -> usize {
        match *c {
            Curve::Line { origin, dir } => {
                let (p, d) = (self.point(origin), self.dir(dir));
                let v = self.add(format_args!("VECTOR('',#{d},{})", real(length)));
                self.add(format_args!("LINE('',#{p},#{v})"))
            }
            Curve::Circle { centre, axis, ref_dir, radius } => {
                let pl = self.placement(centre, axis, ref_dir);
                self.add(format_args!("CIRCLE('',#{pl},{})", real(radius)))
            }
        }
    }
    fn surface(&mut self, s: &FaceSurface) -> usize {
        match *s {
            FaceSurface::Plane { origin, normal, ref_dir } => {
                let pl = self.placement(origin, normal, ref_dir);
                self.add(format_args!("PLANE('',#{pl})"))
            }
            FaceSurface::Sphere { centre, radius, axis, ref_dir } => {
                let pl = self.placement(centre, axis, ref_dir);
                self.add(format_args!("SPHERICAL_SURFACE('',#{pl},{})", real(radius)))
            }
            FaceSurface::Cylinder { origin, axis, ref_dir, radius } => {
                let pl = self.placement(origin, axis, ref_dir);
                self.add(format_args!("CYLINDRICAL_SURFACE('',#{pl},{})", real(radius)))
            }
        }
    }
}

/// Escape a string for a STEP literal (`'` doubled; non-ASCII replaced, the file is ASCII).
fn literal(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii() && !c.is_ascii_control() { c } else { '_' })
        .collect::<String>()
        .replace('\'', "''")
}

/// Write `solid` as a complete AP214 STEP file.
pub fn write_step(solid: &Solid, meta: &StepMeta, w: &mut impl Write) -> io::Result<()> {
    let mut wr = Writer { out: String::with_capacity(200 * (solid.edges.len() + solid.faces.len()) + 4096), next: 1 };
    let name = literal(meta.name);
    // Product structure and units (the AP214 boilerplate every reader expects).
    let app = wr.add(format_args!("APPLICATION_CONTEXT('core data for automotive mechanical design processes')"));
    wr.add(format_args!("APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#{app})"));
    let pctx = wr.add(format_args!("PRODUCT_CONTEXT('',#{app},'mechanical')"));
    let prod = wr.add(format_args!("PRODUCT('{name}','{name}','',(#{pctx}))"));
    wr.add(format_args!("PRODUCT_RELATED_PRODUCT_CATEGORY('part',$,(#{prod}))"));
    let pdf = wr.add(format_args!("PRODUCT_DEFINITION_FORMATION('','',#{prod})"));
    let pdctx = wr.add(format_args!("PRODUCT_DEFINITION_CONTEXT('part definition',#{app},'design')"));
    let pd = wr.add(format_args!("PRODUCT_DEFINITION('design','',#{pdf},#{pdctx})"));
    let pds = wr.add(format_args!("PRODUCT_DEFINITION_SHAPE('','',#{pd})"));
    let mm = wr.add(format_args!("( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) )"));
    let rad = wr.add(format_args!("( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) )"));
    let sr = wr.add(format_args!("( NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT() )"));
    let unc = wr.add(format_args!(
        "UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#{mm},'distance_accuracy_value','confusion accuracy')"
    ));
    let ctx = wr.add(format_args!(
        "( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{unc})) GLOBAL_UNIT_ASSIGNED_CONTEXT((#{mm},#{rad},#{sr})) REPRESENTATION_CONTEXT('','3D') )"
    ));
    let frame = wr.placement(DVec3::ZERO, DVec3::Z, DVec3::X);

    // Topology bottom-up: vertices, edges, faces, shell.
    let verts: Vec<usize> = solid
        .vertices
        .iter()
        .map(|&p| {
            let pt = wr.point(p);
            wr.add(format_args!("VERTEX_POINT('',#{pt})"))
        })
        .collect();
    let edges: Vec<usize> = solid
        .edges
        .iter()
        .map(|e| {
            let (a, b) = (solid.vertices[e.start as usize], solid.vertices[e.end as usize]);
            let c = wr.curve(&e.curve, (b - a).length());
            wr.add(format_args!("EDGE_CURVE('',#{},#{},#{c},.T.)", verts[e.start as usize], verts[e.end as usize]))
        })
        .collect();
    let mut faces = Vec::with_capacity(solid.faces.len());
    for f in &solid.faces {
        let mut bounds = Vec::with_capacity(f.loops.len());
        for (li, lp) in f.loops.iter().enumerate() {
            let uses: Vec<String> = lp
                .iter()
                .map(|u| {
                    let oe = wr.add(format_args!(
                        "ORIENTED_EDGE('',*,*,#{},{})",
                        edges[u.edge as usize],
                        if u.forward { ".T." } else { ".F." }
                    ));
                    format!("#{oe}")
                })
                .collect();
            let el = wr.add(format_args!("EDGE_LOOP('',({}))", uses.join(",")));
            let kind = if li == 0 { "FACE_OUTER_BOUND" } else { "FACE_BOUND" };
            bounds.push(format!("#{}", wr.add(format_args!("{kind}('',#{el},.T.)"))));
        }
        let surf = wr.surface(&f.surface);
        let sense = if f.same_sense { ".T." } else { ".F." };
        faces.push(format!("#{}", wr.add(format_args!("ADVANCED_FACE('',({}),#{surf},{sense})", bounds.join(",")))));
    }
    let shell = wr.add(format_args!("CLOSED_SHELL('',({}))", faces.join(",")));
    let brep = wr.add(format_args!("MANIFOLD_SOLID_BREP('{name}',#{shell})"));
    let rep = wr.add(format_args!("ADVANCED_BREP_SHAPE_REPRESENTATION('{name}',(#{frame},#{brep}),#{ctx})"));
    wr.add(format_args!("SHAPE_DEFINITION_REPRESENTATION(#{pds},#{rep})"));

    write!(
        w,
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('{}'),'2;1');\nFILE_NAME('{name}.step','{}',(''),(''),'lensmold {}','lensmold','');\nFILE_SCHEMA(('AUTOMOTIVE_DESIGN {{ 1 0 10303 214 1 1 1 1 }}'));\nENDSEC;\nDATA;\n",
        literal(meta.description),
        literal(meta.timestamp),
        env!("CARGO_PKG_VERSION"),
    )?;
    w.write_all(wr.out.as_bytes())?;
    w.write_all(b"ENDSEC;\nEND-ISO-10303-21;\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_always_carry_a_point() {
        assert_eq!(real(7.0), "7.");
        assert_eq!(real(-0.0), "0.");
        assert_eq!(real(7.5), "7.5");
        assert_eq!(real(-1.25e-3), "-0.00125");
    }
}
