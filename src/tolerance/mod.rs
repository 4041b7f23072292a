//! The built-in tolerance check (`lensmold check`): does a mold made anywhere inside its tolerance,
//! cast and glued up with real-world errors, still give an array that adapts to bending?
//!
//! Above optics and mechanics: [`deviation`] draws what one casting may differ by (the spec's
//! `[tolerance]`), [`evaluate`] turns a deviated lens into its footprint on the scene (three rungs:
//! response surface, two-stop model, tracer), [`criterion`] says what "adapts" means as a margin, and
//! [`check`] runs the design verdict, the sensitivities, the worst case and the Monte Carlo.

pub mod check;
pub mod criterion;
pub mod deviation;
pub mod evaluate;
pub mod mesh_trace;
