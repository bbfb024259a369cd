//! The shipped models the experiments simulate, embedded in the library so
//! that an installed `dynreg` works without the source tree.

use dynreg_codegen::{LoadOptions, Model, dh};

const SHIPPED: [(&str, &str); 6] = [
    (
        "puma_like_3dof.toml",
        include_str!("../../models/puma_like_3dof.toml"),
    ),
    (
        "planar_3dof.toml",
        include_str!("../../models/planar_3dof.toml"),
    ),
    ("puma560.toml", include_str!("../../models/puma560.toml")),
    (
        "impedance_2dof.toml",
        include_str!("../../models/impedance_2dof.toml"),
    ),
    (
        "puma_planar_235.toml",
        include_str!("../../models/puma_planar_235.toml"),
    ),
    (
        "case_study_4dof.toml",
        include_str!("../../models/case_study_4dof.toml"),
    ),
];

/// A shipped DH model by file name, with (`drive`) or without rotor
/// inertia and friction.
///
/// # Errors
/// An unknown name, or a model that does not load (a defect of the build).
pub fn shipped(name: &str, drive: bool) -> Result<Model, String> {
    let (_, text) = SHIPPED
        .iter()
        .find(|(file, _)| *file == name)
        .ok_or_else(|| format!("no shipped model '{name}'"))?;
    let file = format!("models/{name} (embedded)");
    let model = dh::from_str(text, &file, &LoadOptions::default()).map_err(|e| e.to_string())?;
    Ok(if drive { model } else { model.rigid_only() })
}
