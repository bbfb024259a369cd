//! How a model is read ([`LoadOptions`]) and the entry point that picks
//! the reader by file extension ([`load_model`]).

use std::path::Path;

use nalgebra::Vector3;

use crate::error::ModelError;
use crate::{Model, dh, urdf};

/// How to read a model: joints to lock and a gravity override.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// `(joint name, position)`: the joint is fixed at that position.
    pub locks: Vec<(String, f64)>,
    /// Gravity in the base frame; `None` keeps the file's (DH) or
    /// `[0, 0, −9.81]` (URDF).
    pub gravity: Option<Vector3<f64>>,
    /// URDF links attached by fixed joints that keep a parameter block of
    /// their own (a payload or tool to identify separately) instead of being
    /// merged into the moving body that carries them.
    pub separate: Vec<String>,
    /// How URDF `<mimic>` joints are read.
    pub mimic: MimicMode,
    /// The tool frame (a link or frame name) of the task-space functions;
    /// `None`: a chain's single leaf link (URDF) or the table's `tool` frame
    /// (DH).
    pub tool: Option<String>,
}

/// How URDF `<mimic>` joints are read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MimicMode {
    /// Folded: `q_m = a·q_master + b`, no coordinate, row or `q` entry of
    /// their own ([`crate::mimic`]), as Pinocchio's mimic-aware models.
    #[default]
    Fold,
    /// Mimic joints are ordinary joints with their own coordinate, row and
    /// column, as most URDF parsers read them (the coupling is ignored).
    Independent,
}

impl LoadOptions {
    /// Text that identifies the options, hashed into the model fingerprint.
    pub(crate) fn fingerprint_text(&self) -> String {
        format!(
            "{:?}|{:?}|{:?}{}{}",
            self.locks,
            self.gravity.map(|g| [g.x, g.y, g.z]),
            self.separate,
            self.tool
                .as_ref()
                .map_or(String::new(), |t| format!("|tool={t:?}")),
            // Only a non-default mode changes the hash, so existing
            // content hashes (and golden files) stay as they were.
            match self.mimic {
                MimicMode::Fold => "",
                MimicMode::Independent => "|mimic=independent",
            }
        )
    }
}

/// Reads a model file: `.toml` is a DH table, anything else URDF.
///
/// # Errors
/// An unreadable file, a non-finite gravity override, and every error of
/// the readers ([`urdf::from_str`], [`dh::from_str`]).
pub fn load_model(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        ModelError::new(
            &file,
            "file",
            format!("cannot be read: {e}"),
            "a readable URDF (.urdf) or DH table (.toml) file",
        )
    })?;
    if let Some(g) = &options.gravity
        && g.iter().any(|x| !x.is_finite())
    {
        return Err(ModelError::new(
            &file,
            "--gravity",
            "non-finite gravity",
            "three finite numbers in m/s²",
        ));
    }
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => dh::from_str(&text, &file, options),
        _ => urdf::from_str(&text, &file, options),
    }
}
