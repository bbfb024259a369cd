//! Errors for bad model input: every error names the file, the element, what
//! is wrong and what would be accepted.

use std::fmt;

/// A rejected model input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelError {
    /// The file (or `<string>` for in-memory input).
    pub file: String,
    /// The element: `joint 'elbow'`, `link 'base'`, `key link[2].mass (line 14)`, …
    pub element: String,
    /// What is wrong.
    pub problem: String,
    /// What would be accepted.
    pub expected: String,
}

impl ModelError {
    /// An error naming `file`, `element`, the `problem` and what is `expected`.
    pub fn new(
        file: impl Into<String>,
        element: impl Into<String>,
        problem: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        ModelError {
            file: file.into(),
            element: element.into(),
            problem: problem.into(),
            expected: expected.into(),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.file, self.element, self.problem)?;
        if !self.expected.is_empty() {
            write!(f, " (expected {})", self.expected)?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// Checks shared by the URDF and DH readers; each returns the problem text.
pub(crate) mod check {
    use nalgebra::{Matrix3, SymmetricEigen};

    pub fn finite(values: &[f64]) -> Result<(), String> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(format!("non-finite value {v}")),
            None => Ok(()),
        }
    }

    pub fn mass(m: f64) -> Result<(), String> {
        finite(&[m])?;
        if m < 0.0 {
            return Err(format!("negative mass {m}"));
        }
        Ok(())
    }

    /// Inertia about the centre of mass: finite, positive semi-definite to
    /// 10⁻¹² of the larger of its own largest entry and `robot_scale` (the
    /// largest entry of any body of the model, or 0): exported URDFs carry
    /// rounding noise on their massless links (iCub's head has products of
    /// inertia of 2.4·10⁻³⁵ kg·m² and zero moments), which is no error
    /// beside the robot's real inertias.
    ///
    /// Returns a warning text when the principal moments break the triangle
    /// inequality (physically impossible, but the thesis's PUMA data does).
    pub fn inertia(i: &Matrix3<f64>, robot_scale: f64) -> Result<Option<String>, String> {
        finite(i.as_slice())?;
        let eig = SymmetricEigen::new(*i).eigenvalues;
        let scale = i.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let tol = 1e-12 * scale.max(robot_scale).max(f64::MIN_POSITIVE);
        if eig.iter().any(|&l| l < -tol) {
            return Err(format!(
                "inertia tensor is not positive semi-definite (principal moments {:.6e}, {:.6e}, {:.6e})",
                eig[0], eig[1], eig[2]
            ));
        }
        let mut p = [eig[0], eig[1], eig[2]];
        p.sort_by(f64::total_cmp);
        if p[0] + p[1] < p[2] - 1e-9 * scale.max(robot_scale) {
            return Ok(Some(format!(
                "principal moments {:.4e}, {:.4e}, {:.4e} violate the triangle inequality (no physical body has them); kept as given",
                p[0], p[1], p[2]
            )));
        }
        Ok(None)
    }
}
