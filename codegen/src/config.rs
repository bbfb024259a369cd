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
//! The output file is `<module>.rs`, where the module is the one set with
//! [`Config::module`] or else the model file's stem made an identifier by
//! [`sanitize::module_ident`] (`robot/UR5-arm.urdf` → `ur5_arm.rs`), never
//! the robot name inside the file. Output is deterministic; every input
//! gets a `cargo:rerun-if-changed`.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::LoadOptions;
use crate::emit::ScalarType;
use crate::generate::{Columns, Form, GenerateOptions, Stats, module_source};
use crate::params::ParamKind;
use crate::sanitize;

struct ModelEntry {
    path: PathBuf,
    module: Option<String>,
    options: LoadOptions,
    generate: GenerateOptions,
    lang: Lang,
}

/// The language of the generated code.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lang {
    /// A Rust module `<module>.rs` (default).
    #[default]
    Rust,
    /// C99 `<module>.h` and `<module>.c` (compile them with the `cc` crate).
    C,
}

/// Code-generation configuration for one or more models.
pub struct Config {
    models: Vec<ModelEntry>,
    defaults: GenerateOptions,
    default_load: LoadOptions,
    default_lang: Lang,
    out_dir: Option<PathBuf>,
    rerun_if_changed: bool,
    print_paths: bool,
    warn_operations: usize,
    /// A setter called where it cannot apply; reported by `generate`.
    misuse: Option<String>,
}

impl Default for Config {
    fn default() -> Self {
        Config::new()
    }
}

/// One generated file.
#[derive(Clone, Debug)]
pub struct GeneratedModule {
    /// The module name (and file stem) of the output.
    pub module: String,
    /// The file written.
    pub path: PathBuf,
    /// Sizes and operation counts of the module.
    pub stats: Stats,
}

impl Config {
    /// An empty configuration: no models, default options, output in `$OUT_DIR`.
    pub fn new() -> Config {
        Config {
            models: Vec::new(),
            defaults: GenerateOptions::default(),
            default_load: LoadOptions::default(),
            default_lang: Lang::Rust,
            out_dir: None,
            rerun_if_changed: true,
            print_paths: false,
            warn_operations: 200_000,
            misuse: None,
        }
    }

    /// Adds a model file (URDF or DH TOML). Settings called after it and
    /// before the next `model` (`lock`, `gravity`, `module`, `scalar`,
    /// `params`, `drive`, …) apply to it alone; before the first model they
    /// set the defaults of every model (except `module`, which names one
    /// model and is an error there).
    pub fn model(&mut self, path: impl AsRef<Path>) -> &mut Self {
        self.models.push(ModelEntry {
            path: path.as_ref().to_path_buf(),
            module: None,
            options: self.default_load.clone(),
            generate: self.defaults,
            lang: self.default_lang,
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

    fn set_load(&mut self, f: impl Fn(&mut LoadOptions)) -> &mut Self {
        match self.models.last_mut() {
            Some(m) => f(&mut m.options),
            None => f(&mut self.default_load),
        }
        self
    }

    /// Locks a joint at `value` (rad or m).
    pub fn lock(&mut self, joint: &str, value: f64) -> &mut Self {
        self.set_load(|o| o.locks.push((joint.to_string(), value)))
    }

    /// Overrides the gravity vector.
    pub fn gravity(&mut self, gravity: [f64; 3]) -> &mut Self {
        self.set_load(|o| o.gravity = Some(Vector3::from(gravity)))
    }

    /// The tool frame of the generated task-space functions (a link or
    /// frame name; default: a chain's single leaf link, a DH table's `tool`).
    pub fn tool(&mut self, frame: &str) -> &mut Self {
        self.set_load(|o| o.tool = Some(frame.to_string()))
    }

    /// How URDF `<mimic>` joints are read (default: folded).
    pub fn mimic(&mut self, mimic: crate::MimicMode) -> &mut Self {
        self.set_load(|o| o.mimic = mimic)
    }

    /// Names the last added model's module and output file `<name>.rs`
    /// (a-z, 0-9 and `_`, starting with a letter; checked by `generate`).
    pub fn module(&mut self, name: &str) -> &mut Self {
        match self.current() {
            Some(m) => m.module = Some(name.to_string()),
            None => {
                self.misuse = Some(format!(
                    "Config::module(\"{}\") was called before Config::model: it names one model, so call it after that model",
                    sanitize::comment(name)
                ));
            }
        }
        self
    }

    /// Statements per emitted function before it is split into parts.
    pub fn max_statements(&mut self, statements: usize) -> &mut Self {
        self.set_generate(|g| g.max_statements_per_fn = statements.max(1))
    }

    /// Print each written file as a `cargo:warning` (default off).
    pub fn print_paths(&mut self, on: bool) -> &mut Self {
        self.print_paths = on;
        self
    }

    /// The language: Rust (default) or C (`<module>.h` and `<module>.c`,
    /// functions and constants prefixed `<module>_`).
    pub fn lang(&mut self, lang: Lang) -> &mut Self {
        match self.current() {
            Some(m) => m.lang = lang,
            None => self.default_lang = lang,
        }
        self
    }

    /// The scalar type of the generated code (default `f64`).
    pub fn scalar(&mut self, scalar: ScalarType) -> &mut Self {
        self.set_generate(|g| g.scalar = scalar)
    }

    /// Parameters per body: 10 (default) or the thesis's 16 [2.52].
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

    /// When the functions that take θ may compute in body frames slid along
    /// the joint axes, with bodies symmetric about their joint axes
    /// unturned, and with parallel joints by their compound angle (default:
    /// where that saves 10 % of the operations; see [`crate::frame_slide`],
    /// [`crate::axisymmetric`], [`crate::compound_angles`]);
    /// [`SlideFrames::FewestOperations`](crate::generate::SlideFrames::FewestOperations)
    /// also carries negations ([`crate::factoring`]).
    pub fn slide_frames(&mut self, when: crate::generate::SlideFrames) -> &mut Self {
        self.set_generate(|g| g.slide_frames = when)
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

    /// Generates `<out_dir>/<module>.rs` (or `.h` and `.c`) for every model
    /// and returns the modules with their paths.
    ///
    /// # Errors
    /// A misused setter, an unreadable or invalid model, a module name that
    /// is not an identifier (or given to two models), generation failures
    /// and I/O errors.
    pub fn generate(&self) -> Result<Vec<GeneratedModule>, Box<dyn std::error::Error>> {
        if let Some(misuse) = &self.misuse {
            return Err(misuse.clone().into());
        }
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
            let module = entry_module(entry)?;
            if out.iter().any(|m: &GeneratedModule| m.module == module) {
                return Err(format!(
                    "{}: module name '{module}' is already used by another model of this Config: set Config::module",
                    entry.path.display()
                )
                .into());
            }
            let model = crate::load_model(&entry.path, &entry.options)?;
            let (path, stats) = write_module(&model, entry, &module, &out_dir)?;
            let total = stats.total_operations();
            if total > self.warn_operations && self.rerun_if_changed {
                println!(
                    "cargo:warning=dynreg: model '{}' generates {total} operations ({} bytes of source); compile times grow with it",
                    sanitize::comment(&model.name),
                    stats.bytes
                );
            }
            if self.print_paths {
                println!("cargo:warning=dynreg: wrote {}", path.display());
            }
            out.push(GeneratedModule {
                module,
                path,
                stats,
            });
        }
        Ok(out)
    }
}

/// Writes one model's module in its language; returns the file written
/// (for C the `.c`, with the `.h` beside it).
fn write_module(
    model: &crate::Model,
    entry: &ModelEntry,
    module: &str,
    out_dir: &Path,
) -> Result<(PathBuf, Stats), Box<dyn std::error::Error>> {
    let write = |path: PathBuf, text: &str| {
        write_if_changed(&path, text)
            .map_err(|e| format!("{}: cannot be written: {e}", path.display()))
            .map(|()| path)
    };
    match entry.lang {
        Lang::Rust => {
            let (text, stats) = module_source(model, &entry.generate)?;
            Ok((write(out_dir.join(format!("{module}.rs")), &text)?, stats))
        }
        Lang::C => {
            let c = crate::emit_c::c_module(model, &entry.generate, module)?;
            write(out_dir.join(format!("{module}.h")), &c.header)?;
            Ok((
                write(out_dir.join(format!("{module}.c")), &c.source)?,
                c.stats,
            ))
        }
    }
}

/// The module of one entry: explicit and checked, or from the file stem.
fn entry_module(entry: &ModelEntry) -> Result<String, String> {
    let path = entry.path.display();
    match &entry.module {
        Some(m) => sanitize::check_module_ident(m).map(|()| m.clone()),
        None => {
            let stem = entry
                .path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            sanitize::module_ident(&stem)
        }
    }
    .map_err(|e| format!("{path}: {e}"))
}

/// Writes only when the content differs, so unchanged output keeps its
/// timestamp and does not trigger rebuilds.
///
/// # Errors
/// The I/O error of writing `path`.
pub fn write_if_changed(path: &Path, text: &str) -> std::io::Result<()> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    std::fs::write(path, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = r#"<robot name="not the file name"><link name="base"/><link name="a"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<link name="b"><inertial><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="finger" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="0" upper="0.1" effort="1" velocity="1"/></joint></robot>"#;

    fn arm_file(dir: &Path) -> PathBuf {
        let path = dir.join("My-Arm.urdf");
        std::fs::write(&path, ARM).unwrap();
        path
    }

    #[test]
    fn output_is_named_after_the_file_stem_or_the_module() {
        let dir = tempfile::tempdir().unwrap();
        let arm = arm_file(dir.path());
        let written = Config::new()
            .model(&arm)
            .model(&arm)
            .module("second")
            .out_dir(dir.path().join("out"))
            .emit_rerun_if_changed(false)
            .generate()
            .unwrap();
        let names: Vec<&str> = written.iter().map(|m| m.module.as_str()).collect();
        assert_eq!(names, ["my_arm", "second"]);
        assert!(written[0].path.ends_with("out/my_arm.rs") && written[0].path.exists());
    }

    #[test]
    fn settings_before_the_first_model_are_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let arm = arm_file(dir.path());
        let written = Config::new()
            .lock("finger", 0.05)
            .scalar(ScalarType::F32)
            .model(&arm)
            .out_dir(dir.path())
            .emit_rerun_if_changed(false)
            .generate()
            .unwrap();
        assert_eq!(written[0].stats.dof, 1, "the default lock applies");
        let text = std::fs::read_to_string(&written[0].path).unwrap();
        assert!(text.contains("pub type Scalar = f32;"));
    }

    #[test]
    fn module_before_any_model_is_an_error() {
        let err = Config::new()
            .module("x")
            .out_dir(".")
            .generate()
            .unwrap_err()
            .to_string();
        assert!(err.contains("before Config::model"), "{err}");
    }
}
