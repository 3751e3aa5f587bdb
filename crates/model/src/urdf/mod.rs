//! URDF → [`Model`], in stages: the document indexed (positions, and what the URDF reader
//! does not keep), parsed (urdf-rs), its links and joints checked with located messages,
//! the kinematic tree built (fixed joints merged into their parent body), mimic joints
//! resolved, the geometry placed, and the model made and checked.

mod assemble;
mod document;
mod geometry;
mod index;
mod joints;
mod links;
mod mimic;
mod tree;

use std::path::{Path, PathBuf};

use crate::error::ModelError;
use crate::model::Model;

pub use assemble::{MINIMUM_LINK_MASS, MINIMUM_LINK_RADIUS};
pub use geometry::MAX_CAPSULES_PER_MESH;
pub use mimic::MAX_MIMIC_MULTIPLIER;

/// Builds a model from URDF text. `source` names the document in error messages and
/// anchors relative mesh paths; `packages` are searched for `package://` meshes first; the
/// joints named in `fixed` are taken as fixed (their `<mimic>` left out).
pub(crate) fn load(
    text: &str,
    source: &Path,
    packages: &[PathBuf],
    fixed: &[String],
) -> Result<Model, ModelError> {
    let document = document::Document::new(text, source.to_path_buf());
    let index = index::index(&document)?;
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| document.reader_error(&e.to_string()))?;
    let links = links::links(&document, &index, &robot)?;
    let joints = joints::joints(&document, &index, &robot, &links, fixed)?;
    let mut tree = tree::tree(&document, &index, &robot, &links, &joints)?;
    let dof = mimic::mimic(&document, &index, &robot, &joints, &mut tree, fixed)?;
    let geometry = geometry::geometry(&document, &index, &robot, &links, &mut tree, packages)?;
    let warnings = assemble::give_massless_links_mass(&document, &mut tree);
    let model = assemble::model(&document, &index, &robot, (tree, dof), geometry, warnings)?;
    Ok(Model {
        packages: packages.to_vec(),
        ..model
    })
}
