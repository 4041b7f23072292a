//! Exact geometry: the lens cell closed forms, the cast lens array, the mold and the aperture sheet as
//! B-reps, and their tessellation into welded triangle meshes.
pub mod aperture;
pub mod array;
pub mod brep;
pub mod cell;
pub mod design;
pub mod mesh;
pub mod tessellate;
