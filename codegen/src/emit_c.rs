//! The generated module as C99 (`<module>.h`, `<module>.c`) for C
//! firmware: the same table of functions as the Rust module
//! ([`crate::emit_module`]), each `void <module>_<name>(const double q[DOF],
//! …, double y[DOF][NUM_PARAMS])`, straight-line code (one `const` per live
//! operation, no loops, branches, recursion, allocation or global mutable
//! state), `<math.h>` only; constants as `static const` arrays in the
//! header. As in Rust, each function also comes as `<name>_with_trig`,
//! taking `sin_q` and `cos_q` from `<module>_joint_trig`. `float` modules use `sinf`/`cosf` and `f` literals. Model text
//! reaches the output only through [`crate::sanitize`]'s C escapes.
//!
//! The output compiles warning-free with `-std=c99 -Wall -Wextra
//! -Wpedantic -Wconversion` (checked by the `ffi-check` crate, which also
//! compares every function with the generated Rust). Each function also
//! comes as `<name>_checked`, which reports NaN and infinities
//! ([`checked`]).

use std::fmt::Write as _;

pub mod checked;

use crate::Model;
use crate::columns::BaseMap;
use crate::emit::{ScalarType, StoreSchedule};
use crate::emit_module::{self, GeneratedFunction, Len, ModuleParts, OutputArray, TrigForm};
use crate::expr::{Graph, Id, Input, Node, OpCounts};
use crate::generate::{GenerateError, GenerateOptions};
use crate::sanitize;
use crate::stats::Stats;

/// A generated C module: header and source text.
#[derive(Clone, Debug)]
pub struct CModule {
    /// `<module>.h`.
    pub header: String,
    /// `<module>.c`.
    pub source: String,
    /// Sizes and operation counts.
    pub stats: Stats,
}

/// The C header and source of `model` with identifiers prefixed `prefix_`.
///
/// # Errors
/// A prefix that is not a usable C identifier, or as
/// [`crate::generate::module_source`].
pub fn c_module(
    model: &Model,
    options: &GenerateOptions,
    prefix: &str,
) -> Result<CModule, GenerateError> {
    sanitize::check_c_prefix(prefix).map_err(GenerateError)?;
    let parts = ModuleParts::build(model, options)?;
    let table = parts.table();
    let stats = parts.stats(model, &table, options)?;
    let c = C {
        prefix,
        upper: prefix.to_ascii_uppercase(),
        scalar: options.scalar,
    };
    let mut header = emit_module::header(model, c.scalar_name(), &stats, sanitize::c_comment_line);
    let guard = format!("{}_H", c.upper);
    let _ = writeln!(header, "#ifndef {guard}\n#define {guard}\n");
    header += UNITS;
    header += &c.constants(model, &parts);
    let nq = model.nq();
    let functions: Vec<CFunctions> = table.iter().map(|f| c.functions(f, nq)).collect();
    for (f, s) in functions.iter().zip(&stats.functions) {
        header += &declaration(&doc_lines(&f.doc), &s.counts, &f.signature);
        header += &declaration(&f.trig_doc, &f.trig_counts, &f.trig_signature);
    }
    header += &format!("\n{JOINT_TRIG_DOC}\n{};\n", c.joint_trig_signature());
    header += &c.checked_types();
    header += &c.joint_trig_checked_declaration();
    for f in &table {
        header += &c.checked_declarations(f);
    }
    let _ = writeln!(header, "\n#endif // {guard}");
    let mut source = emit_module::header(model, c.scalar_name(), &stats, sanitize::c_comment_line);
    let _ = writeln!(source, "#include <math.h>\n\n#include \"{prefix}.h\"\n");
    if stats.functions.iter().any(|f| f.counts.signs > 0) {
        source += &c.sign_helper();
    }
    for f in &functions {
        source += &f.definitions;
    }
    source += &c.joint_trig(nq);
    source += "\n";
    source += &c.scan_helper();
    source += &c.joint_trig_checked_definition();
    for f in &table {
        source += &c.checked_definitions(f);
    }
    Ok(CModule {
        header,
        source,
        stats,
    })
}

/// The conventions every function of a header follows.
const UNITS: &str = "\
// Conventions: q in rad (m for prismatic joints), qd in rad/s, qdd in rad/s^2,
// in the order of JOINT_NAMES; torques in N*m (N); parameters in SI units
// (kg, kg*m, kg*m^2) in the order of PARAM_NAMES; tool quantities of the
// TOOL_FRAME origin in base-frame axes, twists and Jacobian rows [v; w];
// matrices row-major, y[row][column]; every output entry is written.
// Output arrays must not overlap the inputs or each other: each entry is
// stored as soon as it is computed, while later ones still read the inputs.

";

/// The emission context: names and the scalar type.
struct C<'a> {
    prefix: &'a str,
    upper: String,
    scalar: ScalarType,
}

impl C<'_> {
    fn scalar_name(&self) -> &'static str {
        match self.scalar {
            ScalarType::F64 => "double",
            ScalarType::F32 => "float",
        }
    }

    fn len(&self, len: Len) -> String {
        match len {
            Len::Dof => format!("{}_DOF", self.upper),
            Len::Params => format!("{}_NUM_PARAMS", self.upper),
            Len::Nonzeros => format!("{}_NNZ", self.upper),
            Len::Fixed(n) => n.to_string(),
        }
    }

    /// `x` as a C literal of the scalar type (negative values parenthesised).
    fn literal(&self, x: f64) -> String {
        let body = match self.scalar {
            ScalarType::F64 => format!("{:?}", x.abs()),
            ScalarType::F32 => format!("{:?}f", x.abs() as f32),
        };
        if x.is_sign_negative() && x != 0.0 {
            format!("(-{body})")
        } else {
            body
        }
    }

    fn signature(&self, name: &str, inputs: &[Input], outputs: &[OutputArray<'_>]) -> String {
        let t = self.scalar_name();
        let inputs = inputs
            .iter()
            .map(|&i| format!("const {t} {}[{}]", c_name(i), self.len(Len::of(i))));
        let outputs = outputs.iter().map(|o| match o {
            OutputArray::Vector { name, len, .. } => format!("{t} {name}[{}]", self.len(*len)),
            OutputArray::Matrix {
                name, rows, cols, ..
            } => format!("{t} {name}[{}][{}]", self.len(*rows), self.len(*cols)),
        });
        let params: Vec<String> = inputs.chain(outputs).collect();
        format!("void {}_{name}({})", self.prefix, params.join(", "))
    }

    /// A table entry's C functions: `name` and `name_with_trig`, one of
    /// them the body and the other a wrapper (as in the Rust module).
    fn functions(&self, f: &GeneratedFunction<'_>, dof: usize) -> CFunctions {
        let signature = self.signature(f.name, f.inputs, &f.outputs);
        let with_trig = format!("{}_with_trig", f.name);
        let trig = TrigForm::of(f);
        let trig_outputs = trig.outputs(f);
        let trig_signature = self.signature(&with_trig, &trig.inputs, &trig_outputs);
        let coordinates = f.graph.trig_coordinates(&f.roots());
        let definitions = if coordinates.is_empty() {
            let forward = self.call(f.name, &["sin_q", "cos_q"], f);
            self.function(&signature, f.inputs, f.graph, &f.outputs)
                + &format!("{trig_signature} {{\n{forward}}}\n\n")
        } else {
            let wrapper = self.trig_wrapper(f, &with_trig, &coordinates, dof);
            format!("{signature} {{\n{wrapper}}}\n\n")
                + &self.function(&trig_signature, &trig.inputs, &trig.graph, &trig_outputs)
        };
        CFunctions {
            doc: f.doc.clone(),
            trig_doc: format!(
                "// `{}_{}` with sin_q[i] = sin(q[i]) and cos_q[i] = cos(q[i]) given (from\n\
                 // {}_joint_trig), so that the functions one control step calls at the same q\n\
                 // share one evaluation of the joint trigonometry. They must be those of q.",
                self.prefix, f.name, self.prefix
            ),
            trig_counts: trig.graph.op_counts(
                &trig_outputs
                    .iter()
                    .flat_map(OutputArray::roots)
                    .collect::<Vec<_>>(),
            ),
            signature,
            trig_signature,
            definitions,
        }
    }

    /// The statements of `name_with_trig` without trigonometry: `(void)` the
    /// unread `unused` inputs, then call `name` with `f`'s parameters.
    fn call(&self, name: &str, unused: &[&str], f: &GeneratedFunction<'_>) -> String {
        let voids: String = unused.iter().map(|u| format!("    (void){u};\n")).collect();
        voids + &self.call_with(name, f.inputs, &f.outputs)
    }

    /// `<prefix>_name(inputs…, outputs…);`.
    fn call_with(&self, name: &str, inputs: &[Input], outputs: &[OutputArray<'_>]) -> String {
        let args: Vec<&str> = inputs
            .iter()
            .map(|&i| c_name(i))
            .chain(outputs.iter().map(OutputArray::name))
            .collect();
        format!("    {}_{name}({});\n", self.prefix, args.join(", "))
    }

    /// The body of `name`: the sines and cosines of `coordinates` (0 for
    /// the others, which the body never reads), then `name_with_trig`.
    fn trig_wrapper(
        &self,
        f: &GeneratedFunction<'_>,
        with_trig: &str,
        coordinates: &[u32],
        dof: usize,
    ) -> String {
        let (t, dof_name, zero) = (self.scalar_name(), self.len(Len::Dof), self.literal(0.0));
        let suffix = self.math_suffix();
        let mut text = format!("    {t} sin_q[{dof_name}];\n    {t} cos_q[{dof_name}];\n");
        for i in 0..dof {
            let _ = if coordinates.contains(&(i as u32)) {
                writeln!(
                    text,
                    "    sin_q[{i}] = sin{suffix}(q[{i}]);\n    cos_q[{i}] = cos{suffix}(q[{i}]);"
                )
            } else {
                writeln!(text, "    sin_q[{i}] = {zero};\n    cos_q[{i}] = {zero};")
            };
        }
        let mut args = vec!["sin_q", "cos_q"];
        args.extend(f.inputs.iter().map(|&i| c_name(i)));
        args.extend(f.outputs.iter().map(OutputArray::name));
        let _ = writeln!(
            text,
            "    {}_{with_trig}({});",
            self.prefix,
            args.join(", ")
        );
        text
    }

    fn joint_trig_signature(&self) -> String {
        self.joint_trig_signature_named("void", "joint_trig")
    }

    /// `returns <prefix>_name(q, sin_q, cos_q)`, as `joint_trig` takes them.
    fn joint_trig_signature_named(&self, returns: &str, name: &str) -> String {
        let (t, n) = (self.scalar_name(), self.len(Len::Dof));
        format!(
            "{returns} {}_{name}(const {t} q[{n}], {t} sin_q[{n}], {t} cos_q[{n}])",
            self.prefix
        )
    }

    /// `prefix_joint_trig`: the sines and cosines of every coordinate.
    fn joint_trig(&self, dof: usize) -> String {
        let suffix = self.math_suffix();
        let mut text = format!("{} {{\n", self.joint_trig_signature());
        for i in 0..dof {
            let _ = writeln!(
                text,
                "    sin_q[{i}] = sin{suffix}(q[{i}]);\n    cos_q[{i}] = cos{suffix}(q[{i}]);"
            );
        }
        text + "}\n"
    }

    /// `""` for `double`'s `sin`, `"f"` for `float`'s `sinf`.
    fn math_suffix(&self) -> &'static str {
        match self.scalar {
            ScalarType::F64 => "",
            ScalarType::F32 => "f",
        }
    }

    /// `prefix_sign(x)`: `sign(0) = 0` (and 0 for NaN), for Coulomb friction.
    fn sign_helper(&self) -> String {
        let (t, zero) = (self.scalar_name(), self.literal(0.0));
        format!(
            "// sign(x) with sign(0) = 0 (and 0 for NaN).\n\
             static inline {t} {p}_sign({t} x) {{\n    return ({t})((x > {zero}) - (x < {zero}));\n}}\n\n",
            p = self.prefix
        )
    }

    fn operand(&self, graph: &Graph, id: Id) -> String {
        match graph.node(id) {
            Node::Const(bits) => self.literal(f64::from_bits(bits)),
            Node::Input(kind, i) => format!("{}[{i}]", c_name(kind)),
            _ => format!("v{id}"),
        }
    }

    fn expression(&self, graph: &Graph, id: Id) -> String {
        let arg = |a: Id| self.operand(graph, a);
        let f = self.math_suffix();
        match graph.node(id) {
            Node::Add(a, b) => format!("{} + {}", arg(a), arg(b)),
            Node::Sub(a, b) => format!("{} - {}", arg(a), arg(b)),
            Node::Mul(a, b) => format!("{} * {}", arg(a), arg(b)),
            Node::Neg(a) => format!("-{}", arg(a)),
            Node::Sin(a) => format!("sin{f}({})", arg(a)),
            Node::Cos(a) => format!("cos{f}({})", arg(a)),
            Node::Sign(a) => format!("{}_sign({})", self.prefix, arg(a)),
            Node::Const(_) | Node::Input(..) => unreachable!("leaves are not statements"),
        }
    }

    /// One function's definition: a `const` per live operation, then
    /// every output entry.
    fn function(
        &self,
        signature: &str,
        inputs: &[Input],
        graph: &Graph,
        outputs: &[OutputArray<'_>],
    ) -> String {
        let mut text = format!("{signature} {{\n");
        // An input a function does not read (e.g. `qd` of a model without
        // velocity terms in it) is still part of the uniform interface.
        for &input in inputs {
            let _ = writeln!(text, "    (void){};", c_name(input));
        }
        let writes = targets(outputs);
        let values: Vec<Id> = writes.iter().map(|(_, id)| *id).collect();
        let order = crate::emit::demand_order(graph, values.iter().copied());
        let schedule = StoreSchedule::new(&order, &values);
        let t = self.scalar_name();
        let store = |text: &mut String, k: usize| {
            let (target, id) = &writes[k];
            let _ = writeln!(text, "    {target} = {};", self.operand(graph, *id));
        };
        for &k in &schedule.leading {
            store(&mut text, k);
        }
        for id in order {
            let _ = writeln!(
                text,
                "    const {t} v{id} = {};",
                self.expression(graph, id)
            );
            for k in schedule.after(id) {
                store(&mut text, k);
            }
        }
        text.push_str("}\n\n");
        text
    }

    /// Sizes as macros, names, nominal parameters, gravity, sparsity,
    /// dropped columns, the base map and the tool frame.
    fn constants(&self, model: &Model, parts: &ModuleParts) -> String {
        let mut text = self.identity_constants(model, parts);
        text += &self.sparsity(parts);
        text += &self.dropped(parts);
        if let Some(k) = &parts.columns.base_map {
            text += &self.base_map(model, parts, k);
        }
        if let Some(tool) = model.tool.as_ref().filter(|t| model.frame(t).is_some()) {
            let _ = writeln!(
                text,
                "// The frame of the tool_* functions (a link or frame of the model).\n\
                 static const char {}_TOOL_FRAME[] = {};\n",
                self.upper,
                sanitize::c_string_literal(tool)
            );
        }
        text
    }

    /// Sizes, model, generator, names, nominal parameters and gravity.
    fn identity_constants(&self, model: &Model, parts: &ModuleParts) -> String {
        let (u, t) = (&self.upper, self.scalar_name());
        let columns = &parts.columns;
        let mut text = String::new();
        let _ = writeln!(
            text,
            "// Number of moving joints (rows of the regressor).\n#define {u}_DOF {}\n\
             // Number of parameters (columns of the regressor).\n#define {u}_NUM_PARAMS {}\n\
             // Number of structurally nonzero entries of Y.\n#define {u}_NNZ {}\n",
            model.nq(),
            columns.kept.len(),
            parts.compact.index.len()
        );
        let _ = writeln!(
            text,
            "// The model, its content hash and the generator version.\n\
             static const char {u}_MODEL_NAME[] = {};\n\
             static const char {u}_MODEL_HASH[] = {};\n\
             static const char {u}_GENERATOR_VERSION[] = {};\n",
            sanitize::c_string_literal(&model.name),
            sanitize::c_string_literal(&model.content_hash),
            sanitize::c_string_literal(env!("CARGO_PKG_VERSION"))
        );
        let _ = writeln!(
            text,
            "// Joint names in row order.\nstatic const char *const {u}_JOINT_NAMES[{u}_DOF] = {{{}}};\n\
             // Parameter names in column order, body.parameter.\n\
             static const char *const {u}_PARAM_NAMES[{u}_NUM_PARAMS] = {{{}}};\n\
             // The model's nominal parameters (SI units).\n\
             static const {t} {u}_THETA_NOMINAL[{u}_NUM_PARAMS] = {{{}}};\n\
             // Gravity in the base frame the code was generated for (m/s^2).\n\
             static const {t} {u}_GRAVITY[3] = {{{}}};\n",
            c_strings(&model.coordinate_names()),
            c_strings(&columns.names),
            self.c_numbers(&columns.nominal),
            self.c_numbers(model.gravity.as_slice()),
        );
        text
    }

    /// `NUM_FULL_PARAMS`, `FULL_PARAM_NAMES`, `BASE_MAP` and (when a base
    /// parameter was left out) `DROPPED_BASE_MAP` of a base-parameter module.
    fn base_map(&self, model: &Model, parts: &ModuleParts, k: &BaseMap) -> String {
        let (u, t) = (&self.upper, self.scalar_name());
        let names = parts.layout.names(model);
        let mut text = format!(
            "// Parameters of the full layout, their names, and theta_b = BASE_MAP * theta.\n\
             #define {u}_NUM_FULL_PARAMS {}\n\
             static const char *const {u}_FULL_PARAM_NAMES[{u}_NUM_FULL_PARAMS] = {{{}}};\n\
             static const {t} {u}_BASE_MAP[{u}_NUM_PARAMS][{u}_NUM_FULL_PARAMS] = {{{}}};\n\
             // Base parameters left out because their nominal value is zero.\n\
             #define {u}_NUM_DROPPED_BASE {}\n",
            k.kept.ncols(),
            c_strings(&names),
            self.c_rows(&k.kept),
            k.dropped.nrows()
        );
        // ISO C has no empty arrays: a module that dropped none has no table.
        if k.dropped.nrows() > 0 {
            let _ = writeln!(
                text,
                "// Their rows: the torque of a full theta is this module's only if\n\
                 // DROPPED_BASE_MAP * theta = 0.\n\
                 static const {t} {u}_DROPPED_BASE_MAP[{u}_NUM_DROPPED_BASE][{u}_NUM_FULL_PARAMS] = {{{}}};",
                self.c_rows(&k.dropped)
            );
        }
        text.push('\n');
        text
    }

    /// The rows of `k` as C initialisers, one per line.
    fn c_rows(&self, k: &nalgebra::DMatrix<f64>) -> String {
        let rows: Vec<String> = k
            .row_iter()
            .map(|row| {
                format!(
                    "{{{}}}",
                    self.c_numbers(&row.iter().copied().collect::<Vec<_>>())
                )
            })
            .collect();
        rows.join(",\n    ")
    }

    /// Comma-separated C literals of `items` in the scalar type.
    fn c_numbers(&self, items: &[f64]) -> String {
        items
            .iter()
            .map(|&x| self.literal(x))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn sparsity(&self, parts: &ModuleParts) -> String {
        let u = &self.upper;
        let sym = &parts.sym;
        let rows: Vec<String> = sym
            .y
            .iter()
            .map(|row| {
                let flags: Vec<&str> = row
                    .iter()
                    .map(|&id| {
                        if sym.graph.constant(id) == Some(0.0) {
                            "0"
                        } else {
                            "1"
                        }
                    })
                    .collect();
                format!("{{{}}}", flags.join(", "))
            })
            .collect();
        let index: Vec<String> = parts
            .compact
            .index
            .iter()
            .map(|(i, k)| format!("{{{i}, {k}}}"))
            .collect();
        format!(
            "// SPARSITY[i][k]: whether Y[i][k] is structurally nonzero.\n\
             static const unsigned char {u}_SPARSITY[{u}_DOF][{u}_NUM_PARAMS] = {{{}}};\n\
             // (row, column) of each entry of {p}_regressor_nonzero, row-major.\n\
             static const unsigned int {u}_NONZERO_INDEX[{u}_NNZ][2] = {{{}}};\n\n",
            rows.join(",\n    "),
            index.join(", "),
            p = self.prefix
        )
    }

    fn dropped(&self, parts: &ModuleParts) -> String {
        let u = &self.upper;
        let dropped = &parts.columns.dropped;
        let mut text = format!(
            "// Columns of the full layout left out of this module, and why.\n#define {u}_NUM_DROPPED {}\n",
            dropped.len()
        );
        // C has no zero-length arrays: the table exists only when non-empty.
        if !dropped.is_empty() {
            let items: Vec<String> = dropped
                .iter()
                .map(|d| {
                    format!(
                        "{{{}, {}}}",
                        sanitize::c_string_literal(&d.name),
                        sanitize::c_string_literal(d.reason)
                    )
                })
                .collect();
            let _ = writeln!(
                text,
                "static const char *const {u}_DROPPED_COLUMNS[{u}_NUM_DROPPED][2] = {{{}}};",
                items.join(", ")
            );
        }
        text.push('\n');
        text
    }
}

/// Each output entry's C place (`y[2][17]`) and value.
fn targets(outputs: &[OutputArray<'_>]) -> Vec<(String, Id)> {
    let mut out = Vec::new();
    for o in outputs {
        match o {
            OutputArray::Vector { name, values, .. } => {
                for (i, &id) in values.iter().enumerate() {
                    out.push((format!("{name}[{i}]"), id));
                }
            }
            OutputArray::Matrix { name, values, .. } => {
                for (i, row) in values.iter().enumerate() {
                    for (k, &id) in row.iter().enumerate() {
                        out.push((format!("{name}[{i}][{k}]"), id));
                    }
                }
            }
        }
    }
    out
}

/// The C name of an input array: the joint trigonometry is `sin_q` and
/// `cos_q`, since `sin` and `cos` would hide `<math.h>`'s.
fn c_name(input: Input) -> &'static str {
    match input {
        Input::Sin => "sin_q",
        Input::Cos => "cos_q",
        other => other.name(),
    }
}

/// One table entry's C text.
struct CFunctions {
    doc: String,
    trig_doc: String,
    trig_counts: OpCounts,
    signature: String,
    trig_signature: String,
    definitions: String,
}

const JOINT_TRIG_DOC: &str = "\
// sin_q[i] = sin(q[i]) and cos_q[i] = cos(q[i]) of every coordinate, for the
// _with_trig functions: a control step that calls several generated functions
// at one q evaluates the joint trigonometry once.";

/// A header declaration with its doc lines and operation count.
fn declaration(doc: &str, counts: &OpCounts, signature: &str) -> String {
    format!(
        "\n{doc}\n// Operation count: {} adds, {} muls, {} negs, {} trig.\n{signature};\n",
        counts.adds, counts.muls, counts.negs, counts.trig
    )
}

/// A table doc string as `//` lines (our own text, never model text).
fn doc_lines(doc: &str) -> String {
    doc.lines()
        .map(|l| format!("//{}", l.trim_end()))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Comma-separated C string literals of `items` (escaped).
fn c_strings(items: &[String]) -> String {
    items
        .iter()
        .map(|s| sanitize::c_string_literal(s))
        .collect::<Vec<_>>()
        .join(", ")
}
