//! Desired joint trajectories of the experiments, each a struct of the
//! parameters that define it (serialised into the experiment's choices).

use dynreg_runtime::Desired;
use serde::Serialize;

/// `q_i = offset_i + amplitude_i · sin(ω t)`: the thesis's PUMA trajectory
/// (§2.4: `θ1 = 60° sin(0.628 t)`, `θ2 = 50° sin(0.628 t) − 90°`,
/// `θ3 = 40° sin(0.628 t)`) with chosen wrist amplitudes.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sinusoid<const N: usize> {
    /// `ω` (rad/s).
    pub omega_rad_s: f64,
    #[serde(with = "degrees")]
    /// Amplitudes (deg).
    pub amplitude_deg: [f64; N],
    #[serde(with = "degrees")]
    /// Offsets (deg).
    pub offset_deg: [f64; N],
}

/// Arrays of any length as JSON lists (serde's arrays stop at 32).
mod degrees {
    use serde::Serializer;
    use serde::ser::SerializeSeq;

    pub fn serialize<S: Serializer, const N: usize>(v: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(N))?;
        for x in v {
            seq.serialize_element(x)?;
        }
        seq.end()
    }
}

impl Sinusoid<6> {
    /// The thesis's PUMA trajectory on joints 1–3; the wrist joints move
    /// with `wrist_amplitude_deg` (the thesis holds them; 0 does too).
    pub fn puma(wrist_amplitude_deg: f64) -> Self {
        let w = wrist_amplitude_deg;
        Sinusoid {
            omega_rad_s: 0.628,
            amplitude_deg: [60.0, 50.0, 40.0, w, w, w],
            offset_deg: [0.0, -90.0, 0.0, 0.0, 0.0, 0.0],
        }
    }
}

impl<const N: usize> Sinusoid<N> {
    /// Desired position, velocity and acceleration at `t`.
    pub fn desired(&self, t: f64) -> Desired<f64, N> {
        let w = self.omega_rad_s;
        let amp = self.amplitude_deg.map(f64::to_radians);
        let offset = self.offset_deg.map(f64::to_radians);
        let (s, c) = (w * t).sin_cos();
        Desired {
            q: std::array::from_fn(|i| offset[i] + amp[i] * s),
            qd: std::array::from_fn(|i| amp[i] * w * c),
            qdd: std::array::from_fn(|i| -amp[i] * w * w * s),
        }
    }
}

/// Case study 2.3.10: `q_i = c_i + a_i f_i(ω t)` with
/// `f = (sin x, cos(x/2), sin(x/3), cos(x/4))`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CaseStudyTrajectory {
    /// Centres `c_i` (rad).
    pub c_rad: [f64; 4],
    /// Amplitudes `a_i` (rad).
    pub a_rad: [f64; 4],
    /// Not given by the thesis.
    pub omega_rad_s: f64,
}

impl Default for CaseStudyTrajectory {
    /// The thesis's centres and amplitudes (an uncertain reading of the
    /// OCR), ω = π rad/s.
    fn default() -> Self {
        use std::f64::consts::PI;
        CaseStudyTrajectory {
            c_rad: [8.0 * PI / 9.0, 2.0 * PI / 3.0, PI / 4.0, 15.0 * PI / 18.0],
            a_rad: [4.0 * PI / 9.0, PI / 3.0, PI / 4.0, 8.0 * PI / 18.0],
            omega_rad_s: PI,
        }
    }
}

impl CaseStudyTrajectory {
    /// Desired position, velocity and acceleration at `t`.
    pub fn desired(&self, t: f64) -> Desired<f64, 4> {
        let w = self.omega_rad_s;
        let (s1, c1) = (w * t).sin_cos();
        let (s2, c2) = (w * t / 2.0).sin_cos();
        let (s3, c3) = (w * t / 3.0).sin_cos();
        let (s4, c4) = (w * t / 4.0).sin_cos();
        let f = [s1, c2, s3, c4];
        let fd = [w * c1, -w / 2.0 * s2, w / 3.0 * c3, -w / 4.0 * s4];
        let fdd = [
            -w * w * s1,
            -w * w / 4.0 * c2,
            -w * w / 9.0 * s3,
            -w * w / 16.0 * c4,
        ];
        let (c, a) = (self.c_rad, self.a_rad);
        Desired {
            q: std::array::from_fn(|i| c[i] + a[i] * f[i]),
            qd: std::array::from_fn(|i| a[i] * fd[i]),
            qdd: std::array::from_fn(|i| a[i] * fdd[i]),
        }
    }
}
