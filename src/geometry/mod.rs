//! Exact geometry: the lens cell closed forms, the cast lens array and the mold as B-reps, and their
//! tessellation into welded triangle meshes.
pub mod array;
pub mod brep;
pub mod cell;
pub mod mesh;
pub mod tessellate;
