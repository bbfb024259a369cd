//! Excitation trajectories for identification (beyond the thesis): per
//! joint a finite Fourier series (Swevers et al.),
//! `q_i(t) = q0_i + Σ_k (a_ik sin(kωt) − b_ik cos(kωt)) / (kω)`, periodic,
//! chosen to minimise the condition number of the base regressor stacked
//! over one period, within the joint limits (the model's, or ±π) and a
//! velocity bound. The search is a seeded, deterministic random-restart
//! hill climb on the coefficients: a good trajectory, not a certified
//! optimum.

use crate::Model;
use crate::base_parameters::base_parameters;
use crate::identification::{Samples, stack};
use crate::params::ParamLayout;

/// One finite-Fourier-series trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct FourierTrajectory {
    /// Fundamental frequency ω (rad/s): the period is `2π/ω`.
    pub omega: f64,
    /// Offsets `q0_i` (the middle of each joint's range).
    pub offset: Vec<f64>,
    /// `a_ik` (joint × harmonic), rad/s.
    pub a: Vec<Vec<f64>>,
    /// `b_ik`, rad/s.
    pub b: Vec<Vec<f64>>,
}

impl FourierTrajectory {
    /// `(q, q̇, q̈)` at time `t`.
    pub fn at(&self, t: f64) -> [Vec<f64>; 3] {
        let n = self.offset.len();
        let [mut q, mut qd, mut qdd] = [self.offset.clone(), vec![0.0; n], vec![0.0; n]];
        for (i, (a_row, b_row)) in self.a.iter().zip(&self.b).enumerate() {
            for (k, (a, b)) in a_row.iter().zip(b_row).enumerate() {
                let w = self.omega * (k + 1) as f64;
                let (s, c) = (w * t).sin_cos();
                q[i] += (a * s - b * c) / w;
                qd[i] += a * c + b * s;
                qdd[i] += w * (b * c - a * s);
            }
        }
        [q, qd, qdd]
    }

    /// `count` samples of one period.
    pub fn samples(&self, count: usize) -> Samples {
        let period = std::f64::consts::TAU / self.omega;
        let mut s = Samples::default();
        for k in 0..count {
            let t = period * k as f64 / count as f64;
            let [q, qd, qdd] = self.at(t);
            s.t.push(t);
            s.q.push(q);
            s.qd.push(qd);
            s.qdd.push(qdd);
            s.tau.push(vec![0.0; self.offset.len()]);
        }
        s
    }
}

/// What [`excite`] searches over and within.
#[derive(Clone, Copy, Debug)]
pub struct ExcitationSettings {
    /// Harmonics per joint.
    pub harmonics: usize,
    /// Period (s).
    pub period_s: f64,
    /// Samples of one period in the stacked regressor.
    pub samples: usize,
    /// Hill-climbing steps.
    pub iterations: usize,
    /// Largest joint speed allowed (rad/s).
    pub max_speed: f64,
    /// Seed of the search.
    pub seed: u64,
}

/// The trajectory found and the condition number of its base regressor.
pub struct Excitation {
    /// The trajectory.
    pub trajectory: FourierTrajectory,
    /// Condition number of the stacked base regressor over one period.
    pub condition_number: f64,
    /// The same for the search's starting trajectory.
    pub initial_condition_number: f64,
}

/// A deterministic uniform number in `[-1, 1)` (splitmix64).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Searches an exciting trajectory for `model`'s base parameters in `layout`.
///
/// # Errors
/// Settings without harmonics, samples or a positive period and speed.
pub fn excite(
    model: &Model,
    layout: ParamLayout,
    settings: &ExcitationSettings,
) -> Result<Excitation, String> {
    if settings.harmonics == 0
        || settings.samples == 0
        || !(settings.period_s > 0.0 && settings.max_speed > 0.0)
    {
        return Err("excitation needs harmonics ≥ 1, samples ≥ 1, a positive period and a positive speed bound".into());
    }
    let n = model.nq();
    let ranges = joint_ranges(model);
    let base = base_parameters(model, layout, 0)?;
    if base.independent.is_empty() {
        return Err("no parameter of the model acts on its joints: nothing to excite".into());
    }
    let condition = |t: &FourierTrajectory| -> f64 {
        if !within(t, &ranges, settings) {
            return f64::INFINITY;
        }
        let (w, _) = stack(model, layout, &t.samples(settings.samples));
        let s = base.regressor(&w).singular_values();
        s.max() / s.min().max(f64::MIN_POSITIVE)
    };
    let mut rng = settings.seed ^ 0xD1B5_4A32_D192_ED03;
    let omega = std::f64::consts::TAU / settings.period_s;
    let scale = 0.2 * settings.max_speed / settings.harmonics as f64;
    let coefficients = |rng: &mut u64| -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                (0..settings.harmonics)
                    .map(|_| scale * uniform(rng))
                    .collect()
            })
            .collect()
    };
    let start = FourierTrajectory {
        omega,
        offset: ranges.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect(),
        a: coefficients(&mut rng),
        b: coefficients(&mut rng),
    };
    let initial = condition(&start);
    let (best, best_value) = random_search(
        &condition,
        (start, initial),
        scale,
        &mut rng,
        settings.iterations,
    );
    Ok(Excitation {
        trajectory: best,
        condition_number: best_value,
        initial_condition_number: initial,
    })
}

/// Each coordinate's joint limits, `[−π, π]` where it has none.
fn joint_ranges(model: &Model) -> Vec<(f64, f64)> {
    (0..model.nq())
        .map(|i| {
            model
                .joints
                .get(i)
                .and_then(|j| j.limits)
                .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI))
        })
        .collect()
}

/// A (1+1) random search on the Fourier coefficients: every coefficient
/// perturbed by a uniform step, kept if the condition number falls (step
/// × 1.2), else dropped (step × 0.97). Returns the best and its value.
fn random_search(
    condition: &dyn Fn(&FourierTrajectory) -> f64,
    (mut best, mut best_value): (FourierTrajectory, f64),
    mut step: f64,
    rng: &mut u64,
    iterations: usize,
) -> (FourierTrajectory, f64) {
    for _ in 0..iterations {
        let mut trial = best.clone();
        for row in trial.a.iter_mut().chain(trial.b.iter_mut()) {
            for x in row.iter_mut() {
                *x += step * uniform(rng);
            }
        }
        let value = condition(&trial);
        if value < best_value {
            best = trial;
            best_value = value;
            step *= 1.2;
        } else {
            step *= 0.97;
        }
    }
    (best, best_value)
}

/// Whether the trajectory stays inside the ranges and the speed bound
/// (checked on a fine grid of one period).
fn within(t: &FourierTrajectory, ranges: &[(f64, f64)], settings: &ExcitationSettings) -> bool {
    let grid = (settings.samples * 4).max(200);
    let period = std::f64::consts::TAU / t.omega;
    (0..grid).all(|k| {
        let [q, qd, _] = t.at(period * k as f64 / grid as f64);
        q.iter().zip(ranges).all(|(x, (lo, hi))| x >= lo && x <= hi)
            && qd.iter().all(|v| v.abs() <= settings.max_speed)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamKind;

    /// The derivatives are those of the positions (central differences)
    /// and the series is periodic.
    #[test]
    fn fourier_rates_are_the_derivatives() {
        let t = FourierTrajectory {
            omega: 0.7,
            offset: vec![0.3, -0.1],
            a: vec![vec![0.4, -0.2, 0.1], vec![0.05, 0.3, -0.25]],
            b: vec![vec![-0.1, 0.2, 0.3], vec![0.2, -0.1, 0.15]],
        };
        let h = 1e-5;
        for &time in &[0.0, 1.3, 4.2] {
            let ([q, qd, qdd], [q1, _, _], [q0, _, _]) =
                (t.at(time), t.at(time + h), t.at(time - h));
            let ([_, v1, _], [_, v0, _]) = (t.at(time + h), t.at(time - h));
            for i in 0..2 {
                assert!(((q1[i] - q0[i]) / (2.0 * h) - qd[i]).abs() < 1e-8);
                assert!(((v1[i] - v0[i]) / (2.0 * h) - qdd[i]).abs() < 1e-7);
            }
            let [p, _, _] = t.at(time + std::f64::consts::TAU / t.omega);
            assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_search_lowers_the_condition_number_within_the_limits() {
        let text = include_str!("../../models/impedance_2dof.toml");
        let model =
            crate::dh::from_str(text, "impedance_2dof.toml", &crate::LoadOptions::default())
                .unwrap();
        let settings = ExcitationSettings {
            harmonics: 3,
            period_s: 10.0,
            samples: 100,
            iterations: 150,
            max_speed: 2.0,
            seed: 1,
        };
        let layout = ParamLayout::new(ParamKind::Ten, false);
        let found = excite(&model, layout, &settings).unwrap();
        assert!(found.condition_number.is_finite());
        assert!(
            found.condition_number < found.initial_condition_number,
            "{} vs {}",
            found.condition_number,
            found.initial_condition_number
        );
        let ranges = [(-std::f64::consts::PI, std::f64::consts::PI); 2];
        assert!(within(&found.trajectory, &ranges, &settings));
    }
}
