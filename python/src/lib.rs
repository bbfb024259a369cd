//! `dynreg._native`: the Python face of `dynreg-codegen`. A [`Model`] is
//! loaded from a URDF or DH table with the CLI's options; its functions take
//! one state (arrays of shape `(n,)`) or a batch (`(S, n)`), evaluate the
//! batch in parallel (rayon) with the interpreter released, and return
//! numpy arrays (`(n, p)` or `(S, n, p)`, …). Errors are `dynreg.ModelError`
//! (loading, generation) or `ValueError` (shapes, non-finite input) with
//! the CLI's messages.

use std::collections::HashMap;
use std::path::PathBuf;

use dynreg_codegen::dynamics::{coriolis_matrix, gravity_torque, mass_matrix};
use dynreg_codegen::identification::{self, Identification, ParamSet, Samples, Weighting};
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::regressor_slotine_li::regressor_slotine_li;
use dynreg_codegen::{LoadOptions, MimicMode, mimic, rnea};
use nalgebra::{DMatrix, DVector, Vector3};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

create_exception!(
    dynreg,
    ModelError,
    PyValueError,
    "A model that cannot be loaded, or code that cannot be generated for it."
);

/// A robot model (URDF or DH table), its parameters and dynamics.
#[pyclass(module = "dynreg", frozen)]
struct Model {
    inner: dynreg_codegen::Model,
    /// Rotor inertia and friction in the dynamics and the parameter layout.
    drive: bool,
}

type Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// An input: any array-like of numbers (lists, tuples, arrays of any float or int dtype).
type In<'py> = numpy::PyArrayLikeDyn<'py, f64, numpy::AllowTypeChange>;

/// One input array, as one state `(n,)` or a batch `(S, n)`.
struct Input {
    values: Vec<f64>,
    batch: Option<usize>,
}

fn input(name: &str, array: &PyReadonlyArrayDyn<'_, f64>, n: usize) -> PyResult<Input> {
    let shape = array.shape().to_vec();
    let batch = match shape.as_slice() {
        [m] if *m == n => None,
        [s, m] if *m == n => Some(*s),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name}: shape {shape:?}, expected ({n},) for one state or (S, {n}) for a batch"
            )));
        }
    };
    let values: Vec<f64> = array.as_array().iter().copied().collect();
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: entry {k} is not finite ({})",
            values[k]
        )));
    }
    Ok(Input { values, batch })
}

/// The common batch size of the inputs (`None`: one state).
fn batch_of(inputs: &[&Input]) -> PyResult<Option<usize>> {
    let first = inputs.first().and_then(|i| i.batch);
    if inputs.iter().any(|i| i.batch != first) {
        return Err(PyValueError::new_err(
            "the inputs mix one state and a batch, or batches of different sizes",
        ));
    }
    Ok(first)
}

impl Model {
    fn n(&self) -> usize {
        self.inner.nq()
    }

    fn layout(&self, sixteen: bool) -> ParamLayout {
        ParamLayout::new(
            if sixteen {
                ParamKind::Sixteen
            } else {
                ParamKind::Ten
            },
            self.drive,
        )
    }

    /// Evaluates `f` on every state of the inputs (in parallel, without the
    /// interpreter) and stacks the results of shape `shape`.
    fn map<'py>(
        &self,
        py: Python<'py>,
        names: &[&str],
        arrays: &[In<'_>],
        shape: &[usize],
        f: impl Fn(&[&[f64]]) -> Vec<f64> + Sync,
    ) -> PyResult<Array<'py>> {
        let n = self.n();
        let inputs: Vec<Input> = names
            .iter()
            .zip(arrays)
            .map(|(name, a)| input(name, a, n))
            .collect::<PyResult<_>>()?;
        let batch = batch_of(&inputs.iter().collect::<Vec<_>>())?;
        let states = batch.unwrap_or(1);
        let per_state: usize = shape.iter().product();
        let values: Vec<f64> = py.detach(|| {
            (0..states)
                .into_par_iter()
                .flat_map_iter(|k| {
                    let slices: Vec<&[f64]> = inputs
                        .iter()
                        .map(|i| &i.values[k * n..(k + 1) * n])
                        .collect();
                    let out = f(&slices);
                    debug_assert_eq!(out.len(), per_state);
                    out
                })
                .collect()
        });
        if let Some(k) = values.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "result entry {k} is not finite (the model's values or the state are too large for f64)"
            )));
        }
        let full: Vec<usize> = batch.into_iter().chain(shape.iter().copied()).collect();
        let array = ArrayD::from_shape_vec(IxDyn(&full), values)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    fn theta_or_nominal(&self, theta: Option<In<'_>>) -> PyResult<Option<DVector<f64>>> {
        let p = self.layout(false).count(&self.inner);
        theta
            .map(|t| {
                let values: Vec<f64> = t.as_array().iter().copied().collect();
                if values.len() != p || t.ndim() != 1 {
                    return Err(PyValueError::new_err(format!(
                        "theta: shape {:?}, expected ({p},) in the order of param_names",
                        t.shape()
                    )));
                }
                if values.iter().any(|x| !x.is_finite()) {
                    return Err(PyValueError::new_err("theta has a non-finite entry"));
                }
                Ok(DVector::from_vec(values))
            })
            .transpose()
    }

    fn tool(&self) -> PyResult<&dynreg_codegen::model::Frame> {
        self.inner
            .tool
            .as_ref()
            .and_then(|t| self.inner.frame(t))
            .ok_or_else(|| {
                ModelError::new_err("the model has no tool frame: load it with tool='LINK'")
            })
    }

    /// `Y(q, q̇, q̈) θ` for a caller's θ.
    fn torque_with(
        &self,
        theta: &DVector<f64>,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> DVector<f64> {
        self.y(self.layout(false), q, qd, qdd) * theta
    }

    /// `C(q, q̇)` for a caller's θ (joint-space `q`, `q̇`): column `c` is
    /// `Y_SL(q, q̇, q̇_r = e_c, 0) θ − Y_SL(q, q̇, 0, 0) θ`, the second term
    /// the gravity and the friction, which do not depend on `q̇_r`.
    fn coriolis_with(&self, theta: &DVector<f64>, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        let (m, n) = (&self.inner, self.n());
        let layout = self.layout(false);
        let zero = vec![0.0; m.dof()];
        let torque = |qd_ref: &[f64]| {
            mimic::reduce_rows(m, &regressor_slotine_li(m, layout, q, qd, qd_ref, &zero)) * theta
        };
        let rest = torque(&zero);
        let columns: Vec<DVector<f64>> = (0..n)
            .map(|c| {
                let mut e = vec![0.0; n];
                e[c] = 1.0;
                torque(&mimic::rates(m, &e)) - &rest
            })
            .collect();
        DMatrix::from_columns(&columns)
    }

    fn y(&self, layout: ParamLayout, q: &[f64], qd: &[f64], qdd: &[f64]) -> DMatrix<f64> {
        let m = &self.inner;
        let y = regressor(
            m,
            layout,
            &mimic::positions(m, q),
            &mimic::rates(m, qd),
            &mimic::rates(m, qdd),
        );
        mimic::reduce_rows(m, &y)
    }
}

/// Row-major entries of a matrix.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

#[pymethods]
impl Model {
    /// Loads a URDF (.urdf) or DH table (.toml): `lock` fixes joints
    /// (`{"joint": value}`), `mimic` is "fold" or "independent", `gravity`
    /// overrides the base-frame gravity, `tool` names the tool frame,
    /// `separate` keeps fixed-attached links as their own parameter blocks,
    /// `drive` adds rotor inertia and friction (dynamics and the columns
    /// `[Im, Fv, Fc]` per joint; off by default, as `dynreg eval`).
    #[new]
    #[pyo3(signature = (path, lock=None, mimic="fold", gravity=None, tool=None, separate=None, drive=false))]
    fn new(
        path: PathBuf,
        lock: Option<HashMap<String, f64>>,
        mimic: &str,
        gravity: Option<[f64; 3]>,
        tool: Option<String>,
        separate: Option<Vec<String>>,
        drive: bool,
    ) -> PyResult<Self> {
        let mimic = match mimic {
            "fold" => MimicMode::Fold,
            "independent" => MimicMode::Independent,
            other => {
                return Err(PyValueError::new_err(format!(
                    "mimic='{other}': expected 'fold' or 'independent'"
                )));
            }
        };
        let mut locks: Vec<(String, f64)> = lock.unwrap_or_default().into_iter().collect();
        locks.sort_by(|a, b| a.0.cmp(&b.0));
        let options = LoadOptions {
            locks,
            gravity: gravity.map(Vector3::from),
            separate: separate.unwrap_or_default(),
            tool,
            mimic,
        };
        let loaded = dynreg_codegen::load_model(&path, &options)
            .map_err(|e| ModelError::new_err(e.to_string()))?;
        let inner = if drive { loaded } else { loaded.rigid_only() };
        Ok(Model { inner, drive })
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Number of coordinates (rows of the regressor).
    #[getter]
    fn dof(&self) -> usize {
        self.n()
    }

    /// Coordinate names in row order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.coordinate_names()
    }

    /// Parameter names of the 10-per-body layout (`body.parameter`).
    #[getter]
    fn param_names(&self) -> Vec<String> {
        self.layout(false).names(&self.inner)
    }

    /// Warnings of the loader (e.g. inertias violating the triangle inequality).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.warnings.clone()
    }

    /// The nominal parameters, 10 per body.
    #[getter]
    fn theta10<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.layout(false)
            .nominal(&self.inner)
            .as_slice()
            .to_vec()
            .into_pyarray(py)
    }

    /// The nominal parameters, the thesis's 16 per body.
    #[getter]
    fn theta16<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.layout(true)
            .nominal(&self.inner)
            .as_slice()
            .to_vec()
            .into_pyarray(py)
    }

    /// The regressor `Y(q, q̇, q̈)` (`τ = Y θ`), shape `(n, p)` or `(S, n, p)`;
    /// `sixteen=True` for the 16-per-body layout.
    #[pyo3(signature = (q, qd, qdd, sixteen=false))]
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
        qdd: In<'_>,
        sixteen: bool,
    ) -> PyResult<Array<'py>> {
        let layout = self.layout(sixteen);
        let shape = [self.n(), layout.count(&self.inner)];
        self.map(py, &["q", "qd", "qdd"], &[q, qd, qdd], &shape, |s| {
            row_major(&self.y(layout, s[0], s[1], s[2]))
        })
    }

    /// Inverse dynamics `τ`: Newton–Euler with the nominal parameters, or
    /// `Y θ` for a given `theta` (10 per body).
    #[pyo3(signature = (q, qd, qdd, theta=None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
        qdd: In<'_>,
        theta: Option<In<'_>>,
    ) -> PyResult<Array<'py>> {
        let theta = self.theta_or_nominal(theta)?;
        let m = &self.inner;
        self.map(
            py,
            &["q", "qd", "qdd"],
            &[q, qd, qdd],
            &[self.n()],
            |s| match &theta {
                Some(t) => self.torque_with(t, s[0], s[1], s[2]).as_slice().to_vec(),
                None => {
                    let (q, qd, qdd) = (
                        mimic::positions(m, s[0]),
                        mimic::rates(m, s[1]),
                        mimic::rates(m, s[2]),
                    );
                    mimic::reduce(m, rnea::inverse_dynamics(m, &q, &qd, &qdd).as_slice())
                }
            },
        )
    }

    /// The mass matrix `H(q)`, shape `(n, n)` or `(S, n, n)` (nominal or `theta`).
    #[pyo3(signature = (q, theta=None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        theta: Option<In<'_>>,
    ) -> PyResult<Array<'py>> {
        let theta = self.theta_or_nominal(theta)?;
        let (m, n) = (&self.inner, self.n());
        self.map(py, &["q"], &[q], &[n, n], |s| match &theta {
            Some(t) => {
                let zero = vec![0.0; n];
                let g = self.torque_with(t, s[0], &zero, &zero);
                let columns: Vec<DVector<f64>> = (0..n)
                    .map(|c| {
                        let mut e = zero.clone();
                        e[c] = 1.0;
                        self.torque_with(t, s[0], &zero, &e) - &g
                    })
                    .collect();
                row_major(&DMatrix::from_columns(&columns))
            }
            None => row_major(&mimic::congruence(
                m,
                &mass_matrix(m, &mimic::positions(m, s[0])),
            )),
        })
    }

    /// The Coriolis matrix `C(q, q̇)` with `Ḣ − 2C` skew-symmetric (the
    /// Christoffel-consistent one, which the Slotine–Li regressor uses),
    /// shape `(n, n)` or `(S, n, n)` (nominal or `theta`).
    #[pyo3(signature = (q, qd, theta=None))]
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
        theta: Option<In<'_>>,
    ) -> PyResult<Array<'py>> {
        let theta = self.theta_or_nominal(theta)?;
        let (m, n) = (&self.inner, self.n());
        self.map(py, &["q", "qd"], &[q, qd], &[n, n], |s| {
            let (q, qd) = (mimic::positions(m, s[0]), mimic::rates(m, s[1]));
            match &theta {
                Some(t) => row_major(&self.coriolis_with(t, &q, &qd)),
                None => row_major(&mimic::congruence(m, &coriolis_matrix(m, &q, &qd))),
            }
        })
    }

    /// The gravity torque `g(q)` (nominal or `theta`).
    #[pyo3(signature = (q, theta=None))]
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        theta: Option<In<'_>>,
    ) -> PyResult<Array<'py>> {
        let theta = self.theta_or_nominal(theta)?;
        let (m, n) = (&self.inner, self.n());
        self.map(py, &["q"], &[q], &[n], |s| match &theta {
            Some(t) => {
                let zero = vec![0.0; n];
                self.torque_with(t, s[0], &zero, &zero).as_slice().to_vec()
            }
            None => mimic::reduce(m, gravity_torque(m, &mimic::positions(m, s[0])).as_slice()),
        })
    }

    /// The tool pose: position `(3,)` and rotation `(3, 3)` (batched: `(S, 3)`, `(S, 3, 3)`).
    fn tool_pose<'py>(&self, py: Python<'py>, q: In<'_>) -> PyResult<(Array<'py>, Array<'py>)> {
        let frame = self.tool()?;
        let zero = vec![0.0; self.n()];
        let both = self.map(py, &["q"], &[q], &[12], |s| {
            let k = tool_kinematics_in_coordinates(&self.inner, frame, s[0], &zero);
            let rotation = (0..9).map(|i| k.rotation[(i / 3, i % 3)]);
            k.position.iter().copied().chain(rotation).collect()
        })?;
        let values = both.readonly();
        let array = values.as_array();
        let batched = array.ndim() == 2;
        let split = |range: std::ops::Range<usize>, shape: &[usize]| -> PyResult<Array<'py>> {
            let rows: Vec<f64> = array
                .rows()
                .into_iter()
                .flat_map(|row| {
                    row.iter()
                        .skip(range.start)
                        .take(range.len())
                        .copied()
                        .collect::<Vec<_>>()
                })
                .collect();
            let states = if batched { array.shape()[0] } else { 1 };
            let full: Vec<usize> = batched
                .then_some(states)
                .into_iter()
                .chain(shape.iter().copied())
                .collect();
            let a = ArrayD::from_shape_vec(IxDyn(&full), rows)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            Ok(a.into_pyarray(py))
        };
        Ok((split(0..3, &[3])?, split(3..12, &[3, 3])?))
    }

    /// The tool's geometric Jacobian, rows `[v; ω]` in base axes: `(6, n)`.
    fn tool_jacobian<'py>(&self, py: Python<'py>, q: In<'_>) -> PyResult<Array<'py>> {
        let frame = self.tool()?;
        let n = self.n();
        let zero = vec![0.0; n];
        self.map(py, &["q"], &[q], &[6, n], |s| {
            let k = tool_kinematics_in_coordinates(&self.inner, frame, s[0], &zero);
            (0..6 * n).map(|i| k.columns[i % n][i / n]).collect()
        })
    }

    /// `J̇ q̇`: the tool's classical acceleration `[a; α]` at `q̈ = 0`, `(6,)`.
    fn tool_bias_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
    ) -> PyResult<Array<'py>> {
        let frame = self.tool()?;
        self.map(py, &["q", "qd"], &[q, qd], &[6], |s| {
            tool_kinematics_in_coordinates(&self.inner, frame, s[0], s[1])
                .bias
                .to_vec()
        })
    }

    /// The base parameters: `names`, `independent` columns, `regrouping`
    /// (`θ_b = K θ`, shape `(b, p)`), identifiably `zero` columns, and per
    /// base parameter whether its coefficients are `exact` (the regrouping
    /// rules alone, no least-squares share).
    fn base_parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let layout = self.layout(false);
        let base = py
            .detach(|| dynreg_codegen::base_parameters::base_parameters(&self.inner, layout, 0))
            .map_err(PyValueError::new_err)?;
        let dict = PyDict::new(py);
        dict.set_item("names", base.names)?;
        dict.set_item("independent", base.independent)?;
        dict.set_item("zero", base.zero)?;
        dict.set_item("exact", base.exact)?;
        let k = &base.regrouping;
        let regrouping = ArrayD::from_shape_vec(IxDyn(&[k.nrows(), k.ncols()]), row_major(k))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        dict.set_item("regrouping", regrouping.into_pyarray(py))?;
        Ok(dict)
    }

    fn __repr__(&self) -> String {
        format!(
            "dynreg.Model('{}', dof={})",
            self.inner.name.escape_debug(),
            self.n()
        )
    }
}

/// Identifies the base (or full) parameters from sampled motion and torque
/// (arrays `(S, n)`; the drive columns if the model was loaded with
/// `drive=True`), as `dynreg identify` (`physical=True`: `--physical`, with
/// `prior_weight` its `--prior-weight`); returns its JSON fields as a dict.
#[pyfunction]
#[pyo3(signature = (model, t, q, qd, qdd, tau, params="base", weighted=true, physical=false,
    prior_weight=dynreg_codegen::physical_identification::PRIOR_WEIGHT))]
#[allow(clippy::too_many_arguments)]
fn identify<'py>(
    py: Python<'py>,
    model: &Model,
    t: Vec<f64>,
    q: In<'_>,
    qd: In<'_>,
    qdd: In<'_>,
    tau: In<'_>,
    params: &str,
    weighted: bool,
    physical: bool,
    prior_weight: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let n = model.n();
    let rows = |name: &str, a: &In<'_>| -> PyResult<Vec<Vec<f64>>> {
        let i = input(name, a, n)?;
        if i.batch != Some(t.len()) {
            return Err(PyValueError::new_err(format!(
                "{name}: expected shape ({}, {n}), one row per time",
                t.len()
            )));
        }
        Ok(i.values.chunks(n).map(<[f64]>::to_vec).collect())
    };
    let samples = Samples {
        t: t.clone(),
        q: rows("q", &q)?,
        qd: rows("qd", &qd)?,
        qdd: rows("qdd", &qdd)?,
        tau: rows("tau", &tau)?,
    };
    let set = param_set(params)?;
    let weighting = if weighted {
        Weighting::PerJointNoise
    } else {
        Weighting::Ordinary
    };
    let layout = model.layout(false);
    let r = py
        .detach(|| {
            if physical {
                dynreg_codegen::physical_identification::identify_physical(
                    &model.inner,
                    model.drive,
                    &samples,
                    prior_weight,
                )
            } else {
                identification::identify(&model.inner, layout, &samples, set, weighting)
            }
        })
        .map_err(PyValueError::new_err)?;
    identification_dict(py, r)
}

/// `params=` of `identify`.
fn param_set(params: &str) -> PyResult<ParamSet> {
    match params {
        "base" => Ok(ParamSet::Base),
        "full" => Ok(ParamSet::Full),
        other => Err(PyValueError::new_err(format!(
            "params='{other}': expected 'base' or 'full'"
        ))),
    }
}

/// The identification result as the dict `identify` returns.
fn identification_dict(py: Python<'_>, r: Identification) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("param_names", r.param_names)?;
    dict.set_item("estimate", r.estimate.into_pyarray(py))?;
    dict.set_item("std_dev", r.std_dev)?;
    dict.set_item("relative_std_pct", r.relative_std_pct)?;
    dict.set_item("determined", r.determined)?;
    dict.set_item("condition_number", r.condition_number)?;
    dict.set_item("residual_rms_per_joint", r.residual_rms_per_joint)?;
    dict.set_item(
        "nominal_residual_rms_per_joint",
        r.nominal_residual_rms_per_joint,
    )?;
    dict.set_item("samples_used", r.samples_used)?;
    dict.set_item(
        "pseudo_inertia_min_eigenvalue",
        r.pseudo_inertia_min_eigenvalue,
    )?;
    Ok(dict)
}

/// Generates code for a model, as `dynreg generate`: `lang="rust"` writes
/// the module source to the file `out`; `lang="c"` writes `name.h` and
/// `name.c` into the directory `out`. Returns the paths written.
#[pyfunction]
#[pyo3(signature = (model, out, lang="rust", name=None, scalar="f64", form="recursive"))]
fn generate(
    model: &Model,
    out: PathBuf,
    lang: &str,
    name: Option<String>,
    scalar: &str,
    form: &str,
) -> PyResult<Vec<PathBuf>> {
    use dynreg_codegen::generate::{Form, GenerateOptions, module_source};
    let options = GenerateOptions {
        scalar: match scalar {
            "f64" => dynreg_codegen::ScalarType::F64,
            "f32" => dynreg_codegen::ScalarType::F32,
            other => {
                return Err(PyValueError::new_err(format!(
                    "scalar='{other}': expected 'f64' or 'f32'"
                )));
            }
        },
        form: match form {
            "recursive" => Form::Recursive,
            "closed" => Form::Closed,
            other => {
                return Err(PyValueError::new_err(format!(
                    "form='{other}': expected 'recursive' or 'closed'"
                )));
            }
        },
        drive: model.drive,
        ..GenerateOptions::default()
    };
    let fail = |e: &dyn std::fmt::Display| ModelError::new_err(e.to_string());
    let write = |path: PathBuf, text: &str| -> PyResult<PathBuf> {
        std::fs::write(&path, text)
            .map_err(|e| fail(&format!("{}: cannot be written: {e}", path.display())))?;
        Ok(path)
    };
    match lang {
        "rust" => {
            let (text, _) = module_source(&model.inner, &options).map_err(|e| fail(&e))?;
            Ok(vec![write(out, &text)?])
        }
        "c" => {
            let name = match name {
                Some(n) => n,
                None => dynreg_codegen::sanitize::module_ident(&model.inner.name)
                    .map_err(|e| fail(&e))?,
            };
            let c = dynreg_codegen::emit_c::c_module(&model.inner, &options, &name)
                .map_err(|e| fail(&e))?;
            std::fs::create_dir_all(&out).map_err(|e| fail(&format!("{}: {e}", out.display())))?;
            Ok(vec![
                write(out.join(format!("{name}.h")), &c.header)?,
                write(out.join(format!("{name}.c")), &c.source)?,
            ])
        }
        other => Err(PyValueError::new_err(format!(
            "lang='{other}': expected 'rust' or 'c'"
        ))),
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    Ok(())
}
