//! What the Chapter 3 (contact) experiments share: the runtime's impedance
//! controllers bound to their generated models, and the outcome they report.

use std::collections::BTreeMap;
use std::marker::PhantomData;

use dynreg_runtime::adaptive_impedance_craig::AdaptiveImpedanceCraig;
use dynreg_runtime::adaptive_impedance_slotine_li::AdaptiveImpedanceSlotineLi;
use dynreg_runtime::impedance::Impedance;
use dynreg_runtime::task_space::TaskSample;
use dynreg_runtime::tirt::Tirt;
use dynreg_runtime::{ControlError, Measurement, ToolModel};

use crate::contact::Plane;
use crate::contact_run::{ContactTrace, TaskController};

/// A task-space controller bound to its model type; an adaptive one
/// reports `offset + θ̂_u[0]`.
pub struct Task<C, R> {
    /// The runtime controller.
    pub controller: C,
    /// Maps the adapted parameter to the reported estimate.
    pub offset: f64,
    model: PhantomData<R>,
}

impl<C, R> Task<C, R> {
    /// `controller` on model `R`.
    pub fn new(controller: C, offset: f64) -> Self {
        Task {
            controller,
            offset,
            model: PhantomData,
        }
    }
}

fn position_offset<const M: usize>(tirt: &Tirt<f64, M>, rows: [usize; M]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, &r) in rows.iter().enumerate() {
        if r < 3 {
            out[r] = tirt.offset()[k];
        }
    }
    out
}

impl<const N: usize, const P: usize, const M: usize, R: ToolModel<N, P, Scalar = f64>>
    TaskController<N> for Task<Impedance<f64, N, P, M>, R>
{
    fn step(
        &mut self,
        m: &Measurement<f64, N>,
        wrench: &[f64; 6],
        v: &TaskSample<f64>,
        dt: f64,
    ) -> Result<[f64; N], ControlError> {
        let force = self.controller.task.select(wrench);
        self.controller.step::<R>(m, &force, v, dt)
    }
}

macro_rules! adaptive_task_impl {
    ($($controller:ident),*) => {$(
        impl<const N: usize, const P: usize, const M: usize, R: ToolModel<N, P, Scalar = f64>>
            TaskController<N> for Task<$controller<f64, N, P, 1, M>, R>
        {
            fn step(
                &mut self,
                m: &Measurement<f64, N>,
                wrench: &[f64; 6],
                v: &TaskSample<f64>,
                dt: f64,
            ) -> Result<[f64; N], ControlError> {
                let force = self.controller.task.select(wrench);
                self.controller.step::<R>(m, &force, v, dt)
            }
            fn estimate(&self) -> Option<f64> {
                Some(self.offset + self.controller.adaptation.estimate[0])
            }
            fn reference_offset(&self) -> Option<[f64; 3]> {
                Some(position_offset(&self.controller.tirt, self.controller.task.rows()))
            }
        }
    )*};
}
adaptive_task_impl!(AdaptiveImpedanceCraig, AdaptiveImpedanceSlotineLi);

/// One contact trace per controller, by name, with the torque limit it ran under.
pub type Traces = BTreeMap<String, (ContactTrace, Option<Vec<f64>>)>;

/// What a contact experiment produced.
pub struct ContactOutcome {
    /// The experiment's CLI name.
    pub name: &'static str,
    /// Name of the adapted quantity.
    pub estimate_name: &'static str,
    /// Its true value.
    pub true_value: f64,
    /// One trace per controller, by name, with the torque limit it ran under.
    pub traces: Traces,
    /// The experiment struct, serialised: every choice it ran with.
    pub choices: serde_json::Value,
    /// `(label, controllers)`: one set of plots each.
    pub plots: Vec<(&'static str, Vec<String>)>,
    /// The walls, for the path plot.
    pub walls: Vec<Plane>,
    /// The plane the path plot shows.
    pub path_view: PathView,
    /// Whether the task has angular rows (orientation error reported).
    pub orientation_task: bool,
    /// Length of the impact transient after each contact onset (s),
    /// excluded from the "sustained contact" figures.
    pub impact_transient_s: f64,
}

/// The plane of a path plot: an origin and two orthonormal axes (base
/// frame), with their labels.
pub struct PathView {
    /// Origin of the plot plane (m).
    pub origin: [f64; 3],
    /// The plot's horizontal and vertical axes (unit, orthogonal).
    pub axes: [[f64; 3]; 2],
    /// Axis labels.
    pub labels: [&'static str; 2],
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl PathView {
    /// The base x–y plane.
    pub fn xy() -> Self {
        PathView {
            origin: [0.0; 3],
            axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            labels: ["x (m)", "y (m)"],
        }
    }

    /// Plot coordinates of a point.
    pub fn project(&self, p: &[f64; 3]) -> (f64, f64) {
        let d = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        (dot(&d, &self.axes[0]), dot(&d, &self.axes[1]))
    }

    /// Where `wall` cuts the plot plane: a segment of half-length `reach`
    /// around the point nearest the origin; `None` if the wall is parallel
    /// to the plot plane.
    pub fn wall_line(&self, wall: &Plane, reach: f64) -> Option<Vec<(f64, f64)>> {
        let (nu, nv) = (
            dot(&self.axes[0], &wall.normal),
            dot(&self.axes[1], &wall.normal),
        );
        let norm2 = nu * nu + nv * nv;
        if norm2 < 1e-12 {
            return None;
        }
        let offset = [
            wall.point[0] - self.origin[0],
            wall.point[1] - self.origin[1],
            wall.point[2] - self.origin[2],
        ];
        let c = dot(&offset, &wall.normal) / norm2;
        let (u0, v0) = (c * nu, c * nv);
        let length = norm2.sqrt();
        let (du, dv) = (-nv / length, nu / length);
        Some(
            (0..=20)
                .map(|i| reach * (f64::from(i) / 10.0 - 1.0))
                .map(|s| (u0 + s * du, v0 + s * dv))
                .collect(),
        )
    }
}
