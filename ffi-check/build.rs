//! Generates every module of `models/registry.rs` as C through the same
//! `Config` firmware users call (`Config::lang(Lang::C)`), plus one model
//! whose names are hostile to C; compiles them all with
//! `-std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror`; and writes the
//! FFI declarations and a table pairing every C function with its Rust
//! counterpart (read from the generated headers, as a C user reads them).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dynreg_codegen::{Columns, Config, Form, Lang, ParamKind, ScalarType};

include!("../models/register.rs");
include!("../models/registry.rs");

/// Names that would break naive C emission: quotes, a trailing backslash
/// (line splice), trigraphs (`??/` is a backslash, `??=` a `#` under
/// `-std=c99`), comment ends, a line break with a directive, format
/// specifiers, `\x` text, non-ASCII and bidi controls.
const HOSTILE: [&str; 6] = [
    "q\"uote\\",
    "tri??/graph??=define",
    "*/ void evil(void) {} /*",
    "line\n#include <evil.h>\n",
    "%s%n\\x41BC",
    "ünï 日本 🤖 \u{202e}gnp",
];

fn xml_attr(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c if c.is_control() => {
                let _ = write!(out, "&#{};", c as u32);
            }
            c => out.push(c),
        }
    }
    out
}

/// A chain with a hostile robot name and hostile joint and link names.
fn hostile_urdf() -> String {
    let inertial = r#"<inertial><origin xyz="0.1 0 0"/><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;
    let mut text = format!(
        "<robot name=\"{}\"><link name=\"base\"/>",
        xml_attr(HOSTILE[2])
    );
    let mut parent = "base".to_string();
    for (k, name) in HOSTILE.iter().enumerate() {
        let link = xml_attr(&format!("{name}L{k}"));
        let axis = ["0 0 1", "0 1 0", "1 0 0"][k % 3];
        let _ = write!(
            text,
            "<link name=\"{link}\">{inertial}</link><joint name=\"{}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{link}\"/><origin xyz=\"0.3 0 0.1\"/><axis xyz=\"{axis}\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>",
            xml_attr(&format!("{name}J{k}"))
        );
        parent = link;
    }
    text + "</robot>"
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/hostile_names.c");
    println!("cargo:rerun-if-changed=../models/registry.rs");
    println!("cargo:rerun-if-changed=../models/register.rs");
    println!("cargo:rerun-if-changed=../README.md");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo"));
    let urdf = out.join("hostile.urdf");
    std::fs::write(&urdf, hostile_urdf()).expect("OUT_DIR is writable");
    let mut config = Config::new();
    config.lang(Lang::C).out_dir(&out);
    register(&mut config, std::path::Path::new("../models"));
    config.model(&urdf).module("hostile");
    let modules = config
        .generate()
        .unwrap_or_else(|e| panic!("C generation failed: {e}"));
    let mut build = cc::Build::new();
    build
        .std("c99")
        .warnings(true)
        .extra_warnings(true)
        .flag("-Wpedantic")
        .flag("-Wconversion")
        .warnings_into_errors(true)
        .include(&out)
        .file("src/hostile_names.c")
        .file(readme_example(&out));
    for m in &modules {
        build.file(&m.path);
    }
    build.compile("dynreg_generated_c");
    let mut declarations = String::new();
    let (mut entries, mut checked) = (String::new(), String::new());
    for m in modules.iter().filter(|m| m.module != "hostile") {
        for f in header_functions(&m.path.with_extension("h")) {
            declarations += &f.declaration();
            match f.checked {
                true => checked += &f.checked_entry(&m.module),
                false => entries += &f.entry(&m.module),
            }
        }
    }
    let table = format!(
        "unsafe extern \"C\" {{\n{declarations}}}\n\n/// Every generated C function and its Rust counterpart.\npub static ENTRIES: &[Entry] = &[\n{entries}];\n\n\
         /// Every generated C `_checked` function and its Rust `checked` counterpart.\npub static CHECKED: &[CheckedEntry] = &[\n{checked}];\n"
    );
    std::fs::write(out.join("ffi_table.rs"), table).expect("OUT_DIR is writable");
}

/// The README's C example (its one ```c block) for the shipped PUMA 560,
/// `my_arm` read as `puma560`, as the body of
/// `dynreg_readme_example(q, qd, qdd_ref, tau, g)`: it must compile and
/// compute what the generated Rust does (`tests/`).
fn readme_example(out: &Path) -> PathBuf {
    let readme = std::fs::read_to_string("../README.md").expect("the README is readable");
    let block = readme
        .split("```c\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("the README has a ```c block");
    let (includes, body): (Vec<&str>, Vec<&str>) =
        block.lines().partition(|l| l.starts_with("#include"));
    let body = body
        .iter()
        .map(|l| format!("    {l}\n"))
        .collect::<String>()
        .replace("double tau[MY_ARM_DOF], g[MY_ARM_DOF], ", "double ")
        .replace("my_arm_", "puma560_")
        .replace("MY_ARM_", "PUMA560_");
    let text = format!(
        "{}\n\nvoid dynreg_readme_example(const double q[PUMA560_DOF], const double qd[PUMA560_DOF],\n    \
         const double qdd_ref[PUMA560_DOF], double tau[PUMA560_DOF], double g[PUMA560_DOF]);\n\n\
         void dynreg_readme_example(const double q[PUMA560_DOF], const double qd[PUMA560_DOF],\n    \
         const double qdd_ref[PUMA560_DOF], double tau[PUMA560_DOF], double g[PUMA560_DOF]) {{\n{body}}}\n",
        includes.join("\n").replace("my_arm", "puma560"),
    );
    let path = out.join("readme_example.c");
    std::fs::write(&path, text).expect("OUT_DIR is writable");
    path
}

/// One C function as the header declares it.
struct CFunction {
    symbol: String,
    name: String,
    float: bool,
    /// A `<module>_non_finite <module>_<name>_checked(…)` function (`name`
    /// without the suffix).
    checked: bool,
    /// `(name, dims)`, inputs then outputs.
    inputs: Vec<(String, Vec<usize>)>,
    outputs: Vec<(String, Vec<usize>)>,
}

/// The `void <module>_<name>(…);` and `<module>_non_finite
/// <module>_<name>_checked(…);` declarations of a generated header, with
/// the sizes of its `#define`s resolved.
fn header_functions(header: &Path) -> Vec<CFunction> {
    let text = std::fs::read_to_string(header).expect("the header was just written");
    let module = header
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default();
    let defines: BTreeMap<&str, usize> = text
        .lines()
        .filter_map(|l| l.strip_prefix("#define "))
        .filter_map(|l| l.split_once(' '))
        .filter_map(|(k, v)| v.parse().ok().map(|v| (k, v)))
        .collect();
    let size = |s: &str| {
        defines
            .get(s)
            .copied()
            .or_else(|| s.parse().ok())
            .expect("a known size")
    };
    let returns_finding = format!("{module}_non_finite ");
    let mut out = Vec::new();
    for line in text.lines() {
        let checked = line.starts_with(&returns_finding);
        let Some(declaration) = line
            .strip_prefix("void ")
            .or_else(|| line.strip_prefix(&returns_finding))
        else {
            continue;
        };
        let (symbol, rest) = declaration.split_once('(').expect("a declaration");
        let params = rest.trim_end_matches(");");
        let name = &symbol[module.len() + 1..];
        let mut f = CFunction {
            symbol: symbol.to_string(),
            name: name.trim_end_matches("_checked").to_string(),
            float: params.contains("float "),
            checked,
            inputs: Vec::new(),
            outputs: Vec::new(),
        };
        for p in params.split(", ") {
            let is_input = p.starts_with("const ");
            let decl = p
                .trim_start_matches("const ")
                .split_once(' ')
                .expect("type name")
                .1;
            let (name, dims) = decl.split_once('[').expect("an array");
            let dims: Vec<usize> = dims.trim_end_matches(']').split("][").map(size).collect();
            let list = if is_input {
                &mut f.inputs
            } else {
                &mut f.outputs
            };
            list.push((name.to_string(), dims));
        }
        out.push(f);
    }
    out
}

impl CFunction {
    fn scalar(&self) -> &'static str {
        if self.float { "f32" } else { "f64" }
    }

    fn declaration(&self) -> String {
        let t = self.scalar();
        let inputs = self.inputs.iter().map(|(n, _)| format!("{n}: *const {t}"));
        let outputs = self.outputs.iter().map(|(n, _)| format!("{n}: *mut {t}"));
        let params: Vec<String> = inputs.chain(outputs).collect();
        let returns = if self.checked { " -> NonFiniteC" } else { "" };
        format!(
            "    pub fn {}({}){returns};\n",
            self.symbol,
            params.join(", ")
        )
    }

    /// A table entry: sizes, the C call and the Rust call on `f64` data.
    fn entry(&self, module: &str) -> String {
        let (t, call) = (self.scalar(), self.call_text());
        let c = format!(
            "let i = narrow::<{t}>(i); let mut w = zeros::<{t}>(o); unsafe {{ {}({}) }}; widen(&w, o);",
            self.symbol, call.c_args
        );
        let rust = format!(
            "{}dynreg::{module}::{}({}); {}",
            call.zeros, self.name, call.rust_args, call.copies
        );
        self.table_row("Entry", module, &call, &c, &rust)
    }

    /// A table entry of a `_checked` function: as [`Self::entry`], each
    /// call returning its finding.
    fn checked_entry(&self, module: &str) -> String {
        let (t, call) = (self.scalar(), self.call_text());
        let c = format!(
            "let i = narrow::<{t}>(i); let mut w = zeros::<{t}>(o); \
             let found = unsafe {{ {}({}) }}; widen(&w, o); c_finding(found)",
            self.symbol, call.c_args
        );
        let finding = |kind: &str| {
            format!(
                "Err(dynreg::{module}::NonFinite::{kind} {{ argument, index }}) => \
                 Some(Finding::{kind}(argument.to_string(), index))"
            )
        };
        let rust = format!(
            "{}let found = dynreg::{module}::checked::{}({}); {}\n        \
             match found {{ Ok(()) => None, {}, {} }}",
            call.zeros,
            self.name,
            call.rust_args,
            call.copies,
            finding("Input"),
            finding("Output")
        );
        self.table_row("CheckedEntry", module, &call, &c, &rust)
    }

    /// One `kind { … }` row of a table with the calls `c` and `rust`.
    fn table_row(&self, kind: &str, module: &str, call: &CallText, c: &str, rust: &str) -> String {
        format!(
            "    {kind} {{ module: \"{module}\", function: \"{}\", inputs: &[{}], outputs: &[{}],\n      \
             c: |i, o| {{ {c} }},\n      rust: |i, o| {{ {rust} }} }},\n",
            self.name, call.input_lens, call.output_lens
        )
    }

    /// The pieces of a table entry's two calls.
    fn call_text(&self) -> CallText {
        let t = self.scalar();
        let len = |d: &[usize]| d.iter().product::<usize>().to_string();
        let lens = |arrays: &[(String, Vec<usize>)]| -> String {
            arrays
                .iter()
                .map(|(_, d)| len(d))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let c_args: Vec<String> = (0..self.inputs.len())
            .map(|k| format!("i[{k}].as_ptr()"))
            .chain((0..self.outputs.len()).map(|k| format!("w[{k}].as_mut_ptr()")))
            .collect();
        let zeros: String = self
            .outputs
            .iter()
            .enumerate()
            .map(|(k, (_, d))| {
                let init = d
                    .iter()
                    .rev()
                    .fold(format!("0.0{t}"), |acc, n| format!("[{acc}; {n}]"));
                format!("let mut r{k} = {init}; ")
            })
            .collect();
        let rust_args: Vec<String> = (0..self.inputs.len())
            .map(|k| format!("&array(&i[{k}])"))
            .chain((0..self.outputs.len()).map(|k| format!("&mut r{k}")))
            .collect();
        let copies: String = self
            .outputs
            .iter()
            .enumerate()
            .map(|(k, (_, d))| {
                let flat = if d.len() == 2 {
                    ".iter().flatten()"
                } else {
                    ".iter()"
                };
                format!("o[{k}] = r{k}{flat}.map(|&x| wide(x)).collect(); ")
            })
            .collect();
        CallText {
            input_lens: lens(&self.inputs),
            output_lens: lens(&self.outputs),
            c_args: c_args.join(", "),
            zeros,
            rust_args: rust_args.join(", "),
            copies,
        }
    }
}

/// The text of a table entry's sizes and calls.
struct CallText {
    input_lens: String,
    output_lens: String,
    c_args: String,
    /// The Rust outputs' declarations, zeroed.
    zeros: String,
    rust_args: String,
    /// The Rust outputs copied into `o`, row-major.
    copies: String,
}
