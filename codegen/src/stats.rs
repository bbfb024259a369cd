//! Sizes and operation counts of a generated module, per generated
//! function, in the order the functions are emitted.

use crate::columns::DroppedColumn;
use crate::expr::OpCounts;
use crate::generate::Form;

/// The operation count of one generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FunctionStats {
    /// The generated function's name.
    pub name: &'static str,
    /// Its operation counts.
    pub counts: OpCounts,
}

/// Sizes and operation counts of a generated module.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Rows of the regressor (coordinates).
    pub dof: usize,
    /// Columns kept.
    pub num_params: usize,
    /// Structurally nonzero entries of `Y`.
    pub nonzeros: usize,
    /// Every generated function, in emission order.
    pub functions: Vec<FunctionStats>,
    /// Columns of the layout left out, with reasons.
    pub dropped: Vec<DroppedColumn>,
    /// Recursive or closed form.
    pub form: Form,
    /// Size of the generated source in bytes.
    pub bytes: usize,
    /// Lines of the generated source.
    pub lines: usize,
}

impl Stats {
    /// The counts of the function `name` (`regressor`, `inverse_dynamics`, …).
    pub fn counts(&self, name: &str) -> Option<OpCounts> {
        self.functions
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.counts)
    }

    /// Operations of every emitted function together.
    pub fn total_operations(&self) -> usize {
        self.functions.iter().map(|f| f.counts.total()).sum()
    }

    /// A human-readable summary (the generated header's lines).
    pub fn summary(&self) -> String {
        let mut out = format!(
            "{:?} form, DOF {}, {} parameters ({} dropped), {} of {} regressor entries structurally nonzero\n",
            self.form,
            self.dof,
            self.num_params,
            self.dropped.len(),
            self.nonzeros,
            self.dof * self.num_params,
        );
        for f in &self.functions {
            out += &format!("{:<17} {}\n", format!("{}:", f.name), describe(&f.counts));
        }
        for d in &self.dropped {
            out += &format!(
                "dropped {}: {}\n",
                crate::sanitize::comment(&d.name),
                d.reason
            );
        }
        out + &format!(
            "generated source: {} lines, {} bytes",
            self.lines, self.bytes
        )
    }
}

fn describe(c: &OpCounts) -> String {
    let sign = if c.signs > 0 {
        format!(", {} sign", c.signs)
    } else {
        String::new()
    };
    format!(
        "{} adds, {} muls, {} negs, {} trig{sign}",
        c.adds, c.muls, c.negs, c.trig
    )
}
