//! The build-script entry point, in the manner of `prost-build`:
//!
//! In `build.rs`:
//!
//! ```no_run
//! dynreg_codegen::Config::new()
//!     .model("models/my_arm.urdf")
//!     .lock("gripper_finger", 0.0)
//!     .generate()
//!     .unwrap();
//! ```
//!
//! and in `src/lib.rs`:
//! `pub mod my_arm { include!(concat!(env!("OUT_DIR"), "/my_arm.rs")); }`.
//!
//! Output is deterministic; every input gets a `cargo:rerun-if-changed`.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::LoadOptions;
use crate::emit::ScalarType;
use crate::generate::{Columns, Form, GenerateOptions, Stats, module_source};
use crate::params::ParamKind;

struct ModelEntry {
    path: PathBuf,
    module: Option<String>,
    options: LoadOptions,
    generate: GenerateOptions,
}

/// Code-generation configuration for one or more models.
pub struct Config {
    models: Vec<ModelEntry>,
    defaults: GenerateOptions,
    out_dir: Option<PathBuf>,
    rerun_if_changed: bool,
    warn_operations: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config::new()
    }
}

/// One generated file.
#[derive(Clone, Debug)]
pub struct GeneratedModule {
    pub module: String,
    pub path: PathBuf,
    pub stats: Stats,
}

impl Config {
    pub fn new() -> Config {
        Config {
            models: Vec::new(),
            defaults: GenerateOptions::default(),
            out_dir: None,
            rerun_if_changed: true,
            warn_operations: 200_000,
        }
    }

    /// Adds a model file (URDF or DH TOML). Settings called after it and
    /// before the next `model` (`lock`, `gravity`, `module`, `scalar`,
    /// `params`, `drive`) apply to it alone; before the first model they set
    /// the defaults.
    pub fn model(&mut self, path: impl AsRef<Path>) -> &mut Self {
        self.models.push(ModelEntry {
            path: path.as_ref().to_path_buf(),
            module: None,
            options: LoadOptions::default(),
            generate: self.defaults,
        });
        self
    }

    fn current(&mut self) -> Option<&mut ModelEntry> {
        self.models.last_mut()
    }

    fn set_generate(&mut self, f: impl Fn(&mut GenerateOptions)) -> &mut Self {
        match self.current() {
            Some(m) => f(&mut m.generate),
            None => f(&mut self.defaults),
        }
        self
    }

    /// Locks a joint of the last added model at `value` (rad or m).
    pub fn lock(&mut self, joint: &str, value: f64) -> &mut Self {
        if let Some(m) = self.current() {
            m.options.locks.push((joint.to_string(), value));
        }
        self
    }

    /// Overrides the gravity vector of the last added model.
    pub fn gravity(&mut self, gravity: [f64; 3]) -> &mut Self {
        if let Some(m) = self.current() {
            m.options.gravity = Some(Vector3::from(gravity));
        }
        self
    }

    /// Names the generated module (default: the model name in snake case).
    pub fn module(&mut self, name: &str) -> &mut Self {
        if let Some(m) = self.current() {
            m.module = Some(name.to_string());
        }
        self
    }

    pub fn scalar(&mut self, scalar: ScalarType) -> &mut Self {
        self.set_generate(|g| g.scalar = scalar)
    }

    pub fn params(&mut self, params: ParamKind) -> &mut Self {
        self.set_generate(|g| g.params = params)
    }

    /// Recursive (Algorithm 2.1, default) or closed (Lagrangian) form.
    pub fn form(&mut self, form: Form) -> &mut Self {
        self.set_generate(|g| g.form = form)
    }

    /// Column policy (default: full for recursive, nonzero for closed).
    pub fn columns(&mut self, columns: Columns) -> &mut Self {
        self.set_generate(|g| g.columns = Some(columns))
    }

    /// Fall back to the recursive form when the closed form is too large.
    pub fn fallback(&mut self, on: bool) -> &mut Self {
        self.set_generate(|g| g.fallback = on)
    }

    /// Adds rotor-inertia and friction columns.
    pub fn drive(&mut self, drive: bool) -> &mut Self {
        self.set_generate(|g| g.drive = drive)
    }

    /// Total operations past which generation fails.
    pub fn size_budget(&mut self, operations: usize) -> &mut Self {
        self.set_generate(|g| g.size_budget = operations)
    }

    /// Output directory (default: `$OUT_DIR`).
    pub fn out_dir(&mut self, dir: impl AsRef<Path>) -> &mut Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines (default on).
    pub fn emit_rerun_if_changed(&mut self, on: bool) -> &mut Self {
        self.rerun_if_changed = on;
        self
    }

    /// Generates `<out_dir>/<module>.rs` for every model.
    pub fn generate(&self) -> Result<Vec<GeneratedModule>, Box<dyn std::error::Error>> {
        let out_dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(
                std::env::var_os("OUT_DIR")
                    .ok_or("OUT_DIR is not set: call Config::out_dir or run from a build script")?,
            ),
        };
        std::fs::create_dir_all(&out_dir)?;
        let mut out = Vec::new();
        for entry in &self.models {
            if self.rerun_if_changed {
                println!("cargo:rerun-if-changed={}", entry.path.display());
            }
            let model = crate::load_model(&entry.path, &entry.options)?;
            let module = entry
                .module
                .clone()
                .unwrap_or_else(|| module_name(&model.name));
            let (text, stats) = module_source(&model, &entry.generate)?;
            let total =
                stats.regressor.total() + stats.inverse_dynamics.total() + stats.gravity.total();
            if total > self.warn_operations && self.rerun_if_changed {
                println!(
                    "cargo:warning=dynreg: model '{}' generates {total} operations ({} bytes of source); compile times grow with it",
                    model.name, stats.bytes
                );
            }
            let path = out_dir.join(format!("{module}.rs"));
            write_if_changed(&path, &text)?;
            out.push(GeneratedModule {
                module,
                path,
                stats,
            });
        }
        Ok(out)
    }
}

/// A Rust identifier from a model name: lower snake case.
pub fn module_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'm');
    }
    s
}

/// Writes only when the content differs, so unchanged output keeps its
/// timestamp and does not trigger rebuilds.
pub fn write_if_changed(path: &Path, text: &str) -> std::io::Result<()> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    std::fs::write(path, text)
}
