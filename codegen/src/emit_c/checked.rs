//! The C module's `<prefix>_<name>_checked` functions (of the plain and the
//! `_with_trig` form of every table entry, and of `joint_trig`), as the
//! Rust module's `checked` ([`crate::emit_checked`]): the inputs scanned for NaN
//! and infinities before the call, the outputs after it, the first finding
//! returned as `<prefix>_non_finite` (kind, argument name, entry index).
//! The scan is the only loop of the C output; the plain functions stay
//! branch-free.

use std::fmt::Write as _;

use super::{C, c_name};
use crate::emit_module::{GeneratedFunction, Len, OutputArray};
use crate::expr::Input;

impl C<'_> {
    /// The header's `<prefix>_finiteness` and `<prefix>_non_finite` types.
    pub(super) fn checked_types(&self) -> String {
        let (p, u) = (self.prefix, &self.upper);
        format!(
            "\n// What a _checked function found: {u}_FINITE (nothing), or the first NaN or\n\
             // infinity in an input ({u}_NON_FINITE_INPUT: nothing was written) or in an\n\
             // output although the inputs were finite ({u}_NON_FINITE_OUTPUT, an overflow:\n\
             // the outputs are not to be used), by argument name and entry index (row-major\n\
             // in a matrix).\n\
             typedef enum {{\n    {u}_FINITE = 0,\n    {u}_NON_FINITE_INPUT = 1,\n    \
             {u}_NON_FINITE_OUTPUT = 2\n}} {p}_finiteness;\n\n\
             typedef struct {{\n    {p}_finiteness kind;\n    const char *argument;\n    \
             int index;\n}} {p}_non_finite;\n"
        )
    }

    /// `f`'s checked declarations, plain and `_with_trig` (their docs
    /// included), for the header.
    pub(super) fn checked_declarations(&self, f: &GeneratedFunction<'_>) -> String {
        Checked::of(f)
            .iter()
            .map(|c| self.checked_declaration(&c.name, &self.checked_signature(c)))
            .collect()
    }

    /// `<prefix>_joint_trig_checked`'s declaration.
    pub(super) fn joint_trig_checked_declaration(&self) -> String {
        self.checked_declaration("joint_trig", &self.joint_trig_checked_signature())
    }

    fn checked_declaration(&self, name: &str, signature: &str) -> String {
        format!(
            "\n// {p}_{name}, its inputs checked for NaN and infinities before the call and its\n\
             // outputs after it.\n{signature};\n",
            p = self.prefix,
        )
    }

    fn checked_signature(&self, c: &Checked<'_, '_>) -> String {
        let plain = self.signature(&format!("{}_checked", c.name), &c.inputs, c.outputs);
        self.returning_finding(&plain)
    }

    fn joint_trig_checked_signature(&self) -> String {
        let finding = format!("{}_non_finite", self.prefix);
        self.joint_trig_signature_named(&finding, "joint_trig_checked")
    }

    /// `void f(…)` as `<prefix>_non_finite f(…)`.
    fn returning_finding(&self, signature: &str) -> String {
        let parameters = signature.strip_prefix("void ").unwrap_or(signature);
        format!("{}_non_finite {parameters}", self.prefix)
    }

    /// The source's static scan helper, before the checked functions.
    pub(super) fn scan_helper(&self) -> String {
        let (p, u, t) = (self.prefix, &self.upper, self.scalar_name());
        format!(
            "// Unless *found holds a finding already: the first non-finite entry of\n\
             // x[0..n) into *found (its index offset + i).\n\
             static void {p}_scan({p}_non_finite *found, {p}_finiteness kind, const char *argument,\n\
             \x20                const {t} *x, int n, int offset) {{\n    \
             for (int i = 0; i < n && found->kind == {u}_FINITE; ++i) {{\n        \
             if (!isfinite(x[i])) {{\n            found->kind = kind;\n            \
             found->argument = argument;\n            found->index = offset + i;\n        \
             }}\n    }}\n}}\n\n"
        )
    }

    /// `f`'s checked definitions, plain and `_with_trig`.
    pub(super) fn checked_definitions(&self, f: &GeneratedFunction<'_>) -> String {
        Checked::of(f)
            .iter()
            .map(|c| {
                let outputs: String = c.outputs.iter().map(|o| self.output_scan(o)).collect();
                let call = self.call_with(&c.name, &c.inputs, c.outputs);
                self.checked_definition(&self.checked_signature(c), &c.inputs, &call, &outputs)
            })
            .collect()
    }

    /// `<prefix>_joint_trig_checked`: `q` scanned, the sines and cosines
    /// after (never non-finite for a finite `q`, scanned as every output is).
    pub(super) fn joint_trig_checked_definition(&self) -> String {
        let (p, u, n) = (self.prefix, &self.upper, self.len(Len::Dof));
        let outputs: String = ["sin_q", "cos_q"]
            .iter()
            .map(|name| {
                format!(
                    "    {p}_scan(&found, {u}_NON_FINITE_OUTPUT, \"{name}\", {name}, {n}, 0);\n"
                )
            })
            .collect();
        let call = format!("    {p}_joint_trig(q, sin_q, cos_q);\n");
        self.checked_definition(
            &self.joint_trig_checked_signature(),
            &[Input::Q],
            &call,
            &outputs,
        )
    }

    /// A checked function: `inputs` scanned, then (if finite) `call` and
    /// the `output_scans`.
    fn checked_definition(
        &self,
        signature: &str,
        inputs: &[Input],
        call: &str,
        output_scans: &str,
    ) -> String {
        let (p, u) = (self.prefix, &self.upper);
        let mut text =
            format!("{signature} {{\n    {p}_non_finite found = {{{u}_FINITE, \"\", 0}};\n");
        for &input in inputs {
            let (name, len) = (c_name(input), self.len(Len::of(input)));
            let _ = writeln!(
                text,
                "    {p}_scan(&found, {u}_NON_FINITE_INPUT, \"{name}\", {name}, {len}, 0);"
            );
        }
        let _ = writeln!(
            text,
            "    if (found.kind != {u}_FINITE) {{\n        return found;\n    }}"
        );
        text + call + output_scans + "    return found;\n}\n\n"
    }

    fn output_scan(&self, output: &OutputArray<'_>) -> String {
        let (p, u) = (self.prefix, &self.upper);
        match output {
            OutputArray::Vector { name, len, .. } => format!(
                "    {p}_scan(&found, {u}_NON_FINITE_OUTPUT, \"{name}\", {name}, {}, 0);\n",
                self.len(*len)
            ),
            OutputArray::Matrix {
                name, rows, cols, ..
            } => {
                let (rows, cols) = (self.len(*rows), self.len(*cols));
                // `row`: no argument is named so (`r` is the tool rotation).
                format!(
                    "    for (int row = 0; row < {rows}; ++row) {{\n        \
                     {p}_scan(&found, {u}_NON_FINITE_OUTPUT, \"{name}\", {name}[row], {cols}, row * {cols});\n    }}\n"
                )
            }
        }
    }
}

/// One checked C function of a table entry: the plain function's name,
/// inputs (the `_with_trig` form's with `sin_q` and `cos_q` first) and
/// outputs.
struct Checked<'f, 'g> {
    name: String,
    inputs: Vec<Input>,
    outputs: &'f [OutputArray<'g>],
}

impl<'f, 'g> Checked<'f, 'g> {
    fn of(f: &'f GeneratedFunction<'g>) -> [Checked<'f, 'g>; 2] {
        let trig_inputs = [Input::Sin, Input::Cos].iter().chain(f.inputs).copied();
        [
            Checked {
                name: f.name.to_string(),
                inputs: f.inputs.to_vec(),
                outputs: &f.outputs,
            },
            Checked {
                name: format!("{}_with_trig", f.name),
                inputs: trig_inputs.collect(),
                outputs: &f.outputs,
            },
        ]
    }
}
