//! Which columns of `Y` a generated module keeps: all, the nonzero ones,
//! or also without nominally zero parameters (the thesis's point-mass
//! [2.70] and COM-on-an-axis [2.71]–[2.80] reductions), each dropped
//! column with its reason.

use nalgebra::DMatrix;

use crate::Model;
use crate::params::ParamLayout;
use crate::symbolic::symbolic_regressor;

/// Column policy of the emitted regressor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Columns {
    /// The full layout.
    Full,
    /// Drop columns that are identically zero for this model.
    NonZero,
    /// Also drop columns whose nominal parameter is zero: the point-mass
    /// [2.70] and principal-axes / COM-on-an-axis [2.71]–[2.80] reductions.
    Reduced,
    /// The base parameters ([`crate::base_parameters`]): the independent
    /// columns, `θ_b = K θ` (`BASE_MAP` in the module).
    Base,
    /// The base parameters without those whose nominal value is zero.
    BaseReduced,
}

/// The columns a module keeps, with their names and nominal values.
#[derive(Clone, Debug)]
pub struct ColumnSet {
    /// Kept columns of the full layout (`kept[k]` is column `k` of `Y`).
    pub kept: Vec<usize>,
    /// Dropped columns with reasons.
    pub dropped: Vec<DroppedColumn>,
    /// Names of the kept parameters.
    pub names: Vec<String>,
    /// Nominal values of the kept parameters (`θ_b` for base sets).
    pub nominal: Vec<f64>,
    /// `θ_b = K θ` of a base column set.
    pub base_map: Option<BaseMap>,
}

/// The regrouping `θ_b = K θ` of a base column set, split by whether the
/// module keeps the base parameter.
#[derive(Clone, Debug)]
pub struct BaseMap {
    /// The rows of the kept base parameters (`BASE_MAP`).
    pub kept: DMatrix<f64>,
    /// The rows of the base parameters left out because their nominal value
    /// is zero (`DROPPED_BASE_MAP`; none for [`Columns::Base`]): a full θ
    /// the module represents has `dropped · θ = 0`.
    pub dropped: DMatrix<f64>,
}

const REGROUPED: &str =
    "regrouped: not identifiable alone, its effect is carried by the base parameters (BASE_MAP)";
const BASE_ZERO: &str = "base parameter with nominal value 0 in the model";

/// The column set of `policy`.
///
/// # Errors
/// For a base policy, a model whose regressor is not finite (see
/// [`base_parameters`](crate::base_parameters::base_parameters)).
pub fn column_set(
    model: &Model,
    layout: ParamLayout,
    policy: Columns,
) -> Result<ColumnSet, String> {
    let all_names = layout.names(model);
    let theta = layout.nominal(model);
    if !matches!(policy, Columns::Base | Columns::BaseReduced) {
        let (kept, dropped) = select_columns(model, layout, policy);
        return Ok(ColumnSet {
            names: kept.iter().map(|&k| all_names[k].clone()).collect(),
            nominal: kept.iter().map(|&k| theta[k]).collect(),
            kept,
            dropped,
            base_map: None,
        });
    }
    let base = crate::base_parameters::base_parameters(model, layout, 0)?;
    let theta_b = base.theta(&theta);
    let scale = theta_b.amax().max(f64::MIN_POSITIVE);
    let keep: Vec<usize> = (0..base.independent.len())
        .filter(|&b| policy == Columns::Base || theta_b[b].abs() > 1e-12 * scale)
        .collect();
    let left_out: Vec<usize> = (0..base.independent.len())
        .filter(|b| !keep.contains(b))
        .collect();
    let kept: Vec<usize> = keep.iter().map(|&b| base.independent[b]).collect();
    let dropped = (0..layout.count(model))
        .filter(|c| !kept.contains(c))
        .map(|c| DroppedColumn {
            name: all_names[c].clone(),
            reason: if base.independent.contains(&c) {
                BASE_ZERO
            } else if base.zero.contains(&c) {
                STRUCTURAL
            } else {
                REGROUPED
            },
        })
        .collect();
    Ok(ColumnSet {
        names: keep.iter().map(|&b| base.names[b].clone()).collect(),
        nominal: keep.iter().map(|&b| theta_b[b]).collect(),
        base_map: Some(BaseMap {
            kept: base.regrouping.select_rows(keep.iter()),
            dropped: base.regrouping.select_rows(left_out.iter()),
        }),
        kept,
        dropped,
    })
}

/// A dropped column and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DroppedColumn {
    /// The column's parameter name, `body.parameter`.
    pub name: String,
    /// Why it was dropped.
    pub reason: &'static str,
}

const STRUCTURAL: &str = "structurally zero: the parameter cannot act on any joint of this model";
const VANISHES: &str = "identically zero: it vanishes at every state (checked at 8 random states), e.g. a mass moment along the only axis that moves the body";
const NOMINAL: &str = "nominal value 0 in the model (point mass [2.70], COM on an axis or principal axes [2.71]-[2.80])";

/// Classifies the columns of `Y` for `policy`: kept indices and dropped
/// columns with reasons.
pub fn select_columns(
    model: &Model,
    layout: ParamLayout,
    policy: Columns,
) -> (Vec<usize>, Vec<DroppedColumn>) {
    let count = layout.count(model);
    if policy == Columns::Full {
        return ((0..count).collect(), Vec::new());
    }
    let (graph, y) = symbolic_regressor(model, layout);
    // Deterministic, well-spread states (no two joints in phase).
    let samples: Vec<Vec<f64>> = (0..8)
        .map(|s| {
            let values = graph.evaluate(|kind, i| {
                let x = f64::from(i) * 1.618 + f64::from(s) * 2.414 + kind as u8 as f64 * 0.577;
                (x * 12.9898).sin() * 2.5
            });
            y.iter().flatten().map(|&id| values[id as usize]).collect()
        })
        .collect();
    let scale = samples
        .iter()
        .flatten()
        .fold(1e-300f64, |m, x| m.max(x.abs()));
    let names = layout.names(model);
    let nominal = layout.nominal(model);
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    for k in 0..count {
        let column = |row: usize| y[row][k];
        let structural = (0..model.nq()).all(|r| graph.constant(column(r)) == Some(0.0));
        let vanishes = samples
            .iter()
            .all(|s| (0..model.nq()).all(|r| s[r * count + k].abs() <= 1e-13 * scale));
        let reason = if structural {
            Some(STRUCTURAL)
        } else if vanishes {
            Some(VANISHES)
        } else if policy == Columns::Reduced && nominal[k] == 0.0 {
            Some(NOMINAL)
        } else {
            None
        };
        match reason {
            Some(reason) => dropped.push(DroppedColumn {
                name: names[k].clone(),
                reason,
            }),
            None => kept.push(k),
        }
    }
    (kept, dropped)
}
