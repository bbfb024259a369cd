//! The target impedance reference trajectory (TIRT) [3.8]: the reference
//! `x_r` the adaptive impedance laws track,
//! `M ẍ_r + B ẋ_r + K x_r = −F̂ + (M ẍ_v + B ẋ_v + K x_v)`.
//!
//! Written as the offset `δ = x_r − x_v` it is the target impedance driven
//! by the force alone, `M δ̈ + B δ̇ + K δ = −F̂`, per task row (diagonal `M`,
//! `B`, `K`). Its state `[δ, δ̇]` is advanced over each sample by the exact
//! zero-order-hold discretisation `z ← Φ z + Γ (−F̂/m)`, `Φ = e^{A dt}`,
//! `Γ = ∫₀^dt e^{Aτ} dτ [0; 1]` (the matrix exponential of the augmented
//! 3 × 3 system, by scaling and squaring of its Taylor series), not by Euler.
//!
//! Contact is detected on the norm of the measured force with hysteresis:
//! it starts when `|F̂| > on`, ends when `|F̂| < off` (`off ≤ on`). At
//! contact onset `δ = δ̇ = 0`, the thesis's initial conditions
//! `x_r = x_v`, `ẋ_r = ẋ_v`. In free motion the force term is dropped, so
//! `x_r = x_v` once `δ` has decayed; after contact `δ` relaxes by the
//! target impedance's own dynamics instead of jumping back to zero (a
//! reset would put a step into the reference).

use crate::ControlError;
use crate::model::JointTrig;
use crate::scalar::Float;
use crate::task_space::{TaskSample, TaskSpace, ToolState};

/// Why a TIRT could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TirtError {
    /// Row `k` has a non-positive mass or stiffness, a negative damping, or
    /// a value that is not finite.
    BadImpedance(usize),
    /// The thresholds are not `0 ≤ off ≤ on` and finite.
    BadThresholds,
}

/// A diagonal target impedance `M`, `B`, `K` over `M` task rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagonalImpedance<S, const M: usize> {
    /// Target inertia per row.
    pub mass: [S; M],
    /// Target damping per row.
    pub damping: [S; M],
    /// Target stiffness per row.
    pub stiffness: [S; M],
}

impl<S: Float, const M: usize> DiagonalImpedance<S, M> {
    /// Checks `m > 0`, `b ≥ 0`, `k > 0` per row.
    pub fn new(mass: [S; M], damping: [S; M], stiffness: [S; M]) -> Result<Self, TirtError> {
        for k in 0..M {
            let finite = mass[k].is_finite() && damping[k].is_finite() && stiffness[k].is_finite();
            if !(finite
                && mass[k] > S::zero()
                && damping[k] >= S::zero()
                && stiffness[k] > S::zero())
            {
                return Err(TirtError::BadImpedance(k));
            }
        }
        Ok(DiagonalImpedance {
            mass,
            damping,
            stiffness,
        })
    }

    /// `M⁻¹(−f − B δ̇ − K δ)` per row: the target's acceleration.
    pub fn acceleration(&self, force: &[S; M], offset: &[S; M], rate: &[S; M]) -> [S; M] {
        core::array::from_fn(|k| {
            (-force[k] - self.damping[k] * rate[k] - self.stiffness[k] * offset[k]) / self.mass[k]
        })
    }
}

/// The offset of the reference from the virtual trajectory at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceOffset<S, const M: usize> {
    /// `δ = x_r − x_v`.
    pub offset: [S; M],
    /// `δ̇`.
    pub rate: [S; M],
    /// `δ̈`.
    pub acceleration: [S; M],
    /// Whether the sample is in contact.
    pub in_contact: bool,
}

/// What one [`Tirt::sample`] advances: `δ`, `δ̇` and contact at the next
/// sample, and the sample time it was advanced over. Small, so that a
/// controller's step carries it to [`Tirt::commit`] without copying the
/// cached discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TirtUpdate<S, const M: usize> {
    offset: [S; M],
    rate: [S; M],
    in_contact: bool,
    dt: S,
}

/// The TIRT's state: `δ`, `δ̇`, contact, and the cached discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tirt<S, const M: usize> {
    /// The target impedance.
    pub impedance: DiagonalImpedance<S, M>,
    on: S,
    off: S,
    offset: [S; M],
    rate: [S; M],
    in_contact: bool,
    cached_dt: S,
    transition: [[[S; 3]; 2]; M],
}

impl<S: Float, const M: usize> Tirt<S, M> {
    /// Contact when `|F̂| > on`, until `|F̂| < off`.
    pub fn new(impedance: DiagonalImpedance<S, M>, on: S, off: S) -> Result<Self, TirtError> {
        if !(on.is_finite() && off.is_finite() && S::zero() <= off && off <= on) {
            return Err(TirtError::BadThresholds);
        }
        Ok(Tirt {
            impedance,
            on,
            off,
            offset: [S::zero(); M],
            rate: [S::zero(); M],
            in_contact: false,
            cached_dt: S::zero(),
            transition: [[[S::zero(); 3]; 2]; M],
        })
    }

    /// The offset at this sample under the (filtered) force `force`, and
    /// the state advanced over `dt`, to be stored by [`Tirt::commit`]
    /// when the controller's step succeeds.
    pub fn sample(&self, force: &[S; M], dt: S) -> (ReferenceOffset<S, M>, TirtUpdate<S, M>) {
        let norm = force.iter().fold(S::zero(), |acc, f| acc + *f * *f).sqrt();
        let in_contact = if self.in_contact {
            norm >= self.off
        } else {
            norm > self.on
        };
        let (offset, rate) = if in_contact && !self.in_contact {
            ([S::zero(); M], [S::zero(); M])
        } else {
            (self.offset, self.rate)
        };
        let drive = if in_contact { *force } else { [S::zero(); M] };
        let current = ReferenceOffset {
            offset,
            rate,
            acceleration: self.impedance.acceleration(&drive, &offset, &rate),
            in_contact,
        };
        let mut next = TirtUpdate {
            offset,
            rate,
            in_contact,
            dt,
        };
        for k in 0..M {
            let [phi_row0, phi_row1] = if dt == self.cached_dt {
                self.transition[k]
            } else {
                self.discretised(k, dt)
            };
            let input = -drive[k] / self.impedance.mass[k];
            let (d, r) = (offset[k], rate[k]);
            next.offset[k] = phi_row0[0] * d + phi_row0[1] * r + phi_row0[2] * input;
            next.rate[k] = phi_row1[0] * d + phi_row1[1] * r + phi_row1[2] * input;
        }
        (current, next)
    }

    /// Stores the state [`Tirt::sample`] returned; a new sample time's
    /// discretisation is cached here, so a fixed-rate loop computes it once.
    pub fn commit(&mut self, next: TirtUpdate<S, M>) {
        self.offset = next.offset;
        self.rate = next.rate;
        self.in_contact = next.in_contact;
        if next.dt != self.cached_dt {
            self.transition = core::array::from_fn(|k| self.discretised(k, next.dt));
            self.cached_dt = next.dt;
        }
    }

    /// The committed offset `δ = x_r − x_v` (at the next sample).
    pub fn offset(&self) -> [S; M] {
        self.offset
    }

    /// Whether the last committed sample was in contact.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// `[Φ | Γ]` (2 × 3) of row `k` over `dt`.
    fn discretised(&self, k: usize, dt: S) -> [[S; 3]; 2] {
        let (m, b, kk) = (
            self.impedance.mass[k],
            self.impedance.damping[k],
            self.impedance.stiffness[k],
        );
        let z = S::zero();
        let augmented = [[z, dt, z], [-kk / m * dt, -b / m * dt, dt], [z, z, z]];
        let e = expm3(&augmented);
        [e[0], e[1]]
    }
}

/// `e^A` of a 3 × 3 matrix: halve until `‖A‖∞ ≤ 1/2`, 14 Taylor terms
/// (relative truncation below 1e-17), square back.
fn expm3<S: Float>(a: &[[S; 3]; 3]) -> [[S; 3]; 3] {
    let norm = a
        .iter()
        .map(|row| row.iter().fold(S::zero(), |acc, x| acc + x.abs()))
        .fold(S::zero(), |m, x| if x > m { x } else { m });
    let mut scale = S::one();
    let mut squarings = 0;
    while norm * scale > S::from_f64(0.5) && squarings < 200 {
        scale = scale * S::from_f64(0.5);
        squarings += 1;
    }
    let scaled = a.map(|row| row.map(|x| x * scale));
    let identity: [[S; 3]; 3] = core::array::from_fn(|i| {
        core::array::from_fn(|j| if i == j { S::one() } else { S::zero() })
    });
    let (mut sum, mut term) = (identity, identity);
    for n in 1..=14 {
        term = multiply(&term, &scaled).map(|row| row.map(|x| x / S::from_f64(n as f64)));
        for i in 0..3 {
            for j in 0..3 {
                sum[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        sum = multiply(&sum, &sum);
    }
    sum
}

fn multiply<S: Float>(a: &[[S; 3]; 3], b: &[[S; 3]; 3]) -> [[S; 3]; 3] {
    core::array::from_fn(|i| {
        core::array::from_fn(|j| (0..3).fold(S::zero(), |acc, k| acc + a[i][k] * b[k][j]))
    })
}

/// The tracking error against the reference `x_r = x_v + δ`: returns
/// `(e, ė, ẍ_r)` with `e = x − x_r`, `ė = ẋ − ẋ_r` in the task rows.
///
/// # Errors
/// As [`TaskSpace::pose_error`].
pub fn reference_error<S: Float, const N: usize, const M: usize>(
    task: &TaskSpace<S, M>,
    tool: &ToolState<S, N, M>,
    virtual_sample: &TaskSample<S>,
    reference: &ReferenceOffset<S, M>,
) -> Result<[[S; M]; 3], ControlError> {
    let from_virtual = task.pose_error(&tool.pose, &virtual_sample.pose)?;
    let (velocity, acceleration) = (
        task.select(&virtual_sample.velocity),
        task.select(&virtual_sample.acceleration),
    );
    Ok([
        core::array::from_fn(|k| from_virtual[k] - reference.offset[k]),
        core::array::from_fn(|k| tool.velocity[k] - velocity[k] - reference.rate[k]),
        core::array::from_fn(|k| acceleration[k] + reference.acceleration[k]),
    ])
}

/// What Algorithms 3.1 and 3.2 compute first at every sample: inputs
/// checked, the force filtered, the TIRT sampled, the tool read and the
/// tracking error against the reference. Nothing is stored yet.
pub(crate) struct Tracked<S, const N: usize, const M: usize> {
    /// The joint trigonometry at the measured `q`, for the step's other calls.
    pub trig: JointTrig<S, N>,
    /// The filtered force (to commit to the filter).
    pub force: [S; M],
    /// The TIRT state for the next sample (to commit).
    pub next_tirt: TirtUpdate<S, M>,
    /// The tool at this sample.
    pub tool: ToolState<S, N, M>,
    /// `e = x − x_r`.
    pub e: [S; M],
    /// `ė = ẋ − ẋ_r`.
    pub ed: [S; M],
    /// `ẍ_r`.
    pub xdd_r: [S; M],
}

/// [`Tracked`] for one sample.
///
/// # Errors
/// Non-finite inputs, a bad sample time, the orientation error's range.
// Inlined into each controller's step so that the ~1.5 kB result is built
// in place rather than copied out of the `Result` (225 fewer instructions
// per Algorithm 3.2 step, Callgrind).
#[inline(always)]
pub(crate) fn track<S: Float, const N: usize, const P: usize, const M: usize, R>(
    task: &TaskSpace<S, M>,
    tirt: &Tirt<S, M>,
    filter: &crate::force_filter::ForceFilter<S, M>,
    m: &crate::Measurement<S, N>,
    force: &[S; M],
    virtual_sample: &TaskSample<S>,
    dt: S,
) -> Result<Tracked<S, N, M>, ControlError>
where
    R: crate::model::ToolModel<N, P, Scalar = S>,
{
    crate::check_task_inputs(m, virtual_sample, dt)?;
    let force = filter.peek(force, dt)?;
    let (reference, next_tirt) = tirt.sample(&force, dt);
    let trig = R::joint_trig(&m.q);
    let tool = task.tool_state::<N, P, R>(&trig, &m.q, &m.qd);
    let [e, ed, xdd_r] = reference_error(task, &tool, virtual_sample, &reference)?;
    Ok(Tracked {
        trig,
        force,
        next_tirt,
        tool,
        e,
        ed,
        xdd_r,
    })
}
