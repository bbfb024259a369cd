//! The C module's `<prefix>_<name>_checked` functions, as the Rust
//! module's `checked` ([`crate::emit_checked`]): the inputs scanned for NaN
//! and infinities before the call, the outputs after it, the first finding
//! returned as `<prefix>_non_finite` (kind, argument name, entry index).
//! The scan is the only loop of the C output; the plain functions stay
//! branch-free.

use std::fmt::Write as _;

use super::{C, c_name};
use crate::emit_module::{GeneratedFunction, Len, OutputArray};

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

    /// `f`'s checked declaration (its doc included), for the header.
    pub(super) fn checked_declaration(&self, f: &GeneratedFunction<'_>) -> String {
        format!(
            "\n// {p}_{name}, its inputs checked for NaN and infinities before the call and its\n\
             // outputs after it.\n{};\n",
            self.checked_signature(f),
            p = self.prefix,
            name = f.name
        )
    }

    fn checked_signature(&self, f: &GeneratedFunction<'_>) -> String {
        let plain = self.signature(&format!("{}_checked", f.name), f.inputs, &f.outputs);
        let parameters = plain.strip_prefix("void ").unwrap_or(&plain);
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

    /// `f`'s checked definition.
    pub(super) fn checked_definition(&self, f: &GeneratedFunction<'_>) -> String {
        let (p, u) = (self.prefix, &self.upper);
        let mut text = format!(
            "{} {{\n    {p}_non_finite found = {{{u}_FINITE, \"\", 0}};\n",
            self.checked_signature(f)
        );
        for &input in f.inputs {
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
        text += &self.call(f.name, &[], f);
        for output in &f.outputs {
            text += &self.output_scan(output);
        }
        text + "    return found;\n}\n\n"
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
