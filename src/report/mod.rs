//! Reports: serializable summaries and SVG plots. Writers take `impl Write`; only the CLI opens files.
//! A report renders data the pipeline computed; it runs no model.
//!
//! [`plot`] is the shared SVG line-plot writer (every plot ships with its JSON source data);
//! [`trace`] is the `lensmold trace` report, [`mechanics`] its deformation part, [`gap`] the
//! `--study fov-gap` report, [`fabrication`] the machining-aids section of `lensmold build`'s
//! `build.json` (a `From` of fabrication's plain types) and [`fabrication_md`] its `fabrication.md`,
//! [`machining`] its G-code programs and cutting simulation and [`setup_md`] the machinist's
//! `setup.md`; [`build`] is `build.json`, the manifest of `lensmold build`; [`check`] is `check.json`
//! of `lensmold check`, [`check_doc`] its `check.md`, `check.html` and plots; [`render`] is
//! `lensmold render`'s `render.json`.
pub mod bench;
pub mod build;
pub mod check;
pub mod check_doc;
pub mod fabrication;
pub mod fabrication_md;
pub mod gap;
pub mod machining;
pub mod mechanics;
pub mod plot;
pub mod render;
pub mod setup_md;
pub mod trace;

use crate::optics::FrontModel;

/// A front model as the reports name it (`"exact"`, `"fitted-sphere"`, `"surrogate"`: its clap name),
/// for `#[serde(serialize_with)]`: the optics enum derives no serde, so it can change without
/// changing a file format.
pub fn front_name<S: serde::Serializer>(front: &FrontModel, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(front.name())
}
