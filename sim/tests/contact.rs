//! The contact simulator and the Chapter 3 experiments: energy through
//! repeated impacts on a stiff wall, the wall never pulls, and each
//! experiment's outcome against the thesis's statements (with the margins
//! of docs/reproduction.md).

use dynreg_sim::contact::{Environment, Plane, ToolContact, contact_step};
use dynreg_sim::contact_report::summary_entry;
use dynreg_sim::experiments::impedance_wall::ImpedanceWall;
use dynreg_sim::experiments::puma_235_contact::Puma235Contact;
use dynreg_sim::experiments::puma_impedance::PumaImpedance;
use dynreg_sim::experiments::task::ContactOutcome;
use dynreg_sim::models::shipped;
use nalgebra::Vector3;
use serde_json::Value;

fn energy(contact: &ToolContact<'_>, q: &[f64], qd: &[f64]) -> f64 {
    let kinetic = dynreg_codegen::dynamics::kinetic_energy(contact.model, q, qd);
    let (p, _, _) = contact.state(q, qd);
    kinetic + contact.environment.energy(&p)
}

/// The passive 2-DOF arm without gravity spins about its base and hits a
/// 10⁵ N/m wall again and again: without damping the energy must not grow
/// (beyond RK4's truncation error at the step `contact_step` picks), with
/// damping it must fall, and the wall never pulls.
#[test]
fn energy_does_not_grow_through_repeated_impacts() {
    let mut model = shipped("impedance_2dof.toml", false).unwrap();
    model.gravity = Vector3::zeros();
    let frame = model.frame("tool").unwrap().clone();
    for damping in [0.0, 50.0] {
        let environment = Environment {
            planes: vec![Plane::new([-1.5, 0.0, 0.0], [1.0, 0.0, 0.0], 1e5, damping).unwrap()],
        };
        let contact = ToolContact {
            model: &model,
            frame: &frame,
            environment: &environment,
        };
        let (mut q, mut qd) = (vec![0.0, 0.8], vec![3.0, 0.0]);
        let initial = energy(&contact, &q, &qd);
        let h = contact_step(1e5, 0.5, 5e-4);
        let (mut impacts, mut inside) = (0, false);
        for _ in 0..(12.0 / h) as usize {
            contact.step(&mut q, &mut qd, &[0.0, 0.0], h).unwrap();
            let (p, _, force) = contact.state(&q, &qd);
            assert!(force.dot(&Vector3::x()) >= 0.0, "the wall pulled: {force}");
            let now = environment.in_contact(&p);
            if now && !inside {
                impacts += 1;
            }
            inside = now;
        }
        let last = energy(&contact, &q, &qd);
        assert!(impacts >= 3, "only {impacts} impacts");
        // RK4 across the kink of the penalty force at zero depth: truncation
        // errors of either sign, bounded well below 1e-4 of the energy.
        assert!(
            last <= initial * (1.0 + 1e-4),
            "damping {damping}: energy grew {initial} → {last}"
        );
        if damping > 0.0 {
            assert!(
                last < 0.999 * initial,
                "damping {damping}: energy {initial} → {last}"
            );
        } else {
            assert!(
                last > 0.99 * initial,
                "an undamped wall lost {initial} → {last}"
            );
        }
    }
}

fn entry(outcome: &ContactOutcome, name: &str) -> Value {
    let (trace, limit) = &outcome.traces[name];
    summary_entry(trace, limit.as_deref(), outcome)
}

fn number(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key}: {v}"))
}

/// §3.7: m2 converges in the first free-motion part and at the end; the
/// conventional law with the exact model imposes the target; Algorithm 3.2
/// needs less torque than Algorithm 3.1.
#[test]
fn impedance_wall_reproduces_the_thesis() {
    let outcome = ImpedanceWall::default().run().unwrap();
    for name in ["algorithm_3_1", "algorithm_3_2"] {
        let (trace, _) = &outcome.traces[name];
        let at = |t: f64| trace.estimate[(t * 1000.0) as usize].unwrap();
        assert!(
            (at(0.7) - 1.0).abs() < 0.05,
            "{name}: m2 {} before contact",
            at(0.7)
        );
        let summary = entry(&outcome, name);
        assert!((number(&summary["final_estimates"], "m2") - 1.0).abs() < 0.05);
        assert_eq!(summary["rejected_samples"], 0);
    }
    let exact = entry(&outcome, "conventional_exact_m2");
    let wrong = entry(&outcome, "conventional_wrong_m2");
    let sustained = |v: &Value| number(v, "sustained_contact_force_rms_error_N");
    assert!(
        sustained(&exact) < 5.0 && sustained(&wrong) > 2.0 * sustained(&exact),
        "{exact}\n{wrong}"
    );
    let craig = entry(&outcome, "algorithm_3_1");
    let slotine = entry(&outcome, "algorithm_3_2");
    assert!(number(&craig, "estimate_max_deviation_in_sustained_contact_pct") < 20.0);
    // The thesis's "Algorithm 3.2 needs clearly less torque" does not hold
    // here (docs/reproduction.md): both carry the same Jᵀ F̂ of the contact.
    let ratio = number(&slotine, "rms_torque_Nm") / number(&craig, "rms_torque_Nm");
    assert!((0.8..1.25).contains(&ratio), "torque ratio {ratio}");
}

/// §3.8: the last link's mass converges to 1.36 kg from 3 kg, the contact
/// barely disturbs it, the contact lasts about as long as the thesis's.
#[test]
fn puma_235_contact_reproduces_the_thesis() {
    let outcome = Puma235Contact::default().run().unwrap();
    let adaptive = entry(&outcome, "algorithm_3_2");
    assert!((number(&adaptive["final_estimates"], "m_last") - 1.36).abs() < 0.03);
    assert!(number(&adaptive, "estimate_max_deviation_in_contact_pct") < 20.0);
    let interval = adaptive["contact_interval_s"].as_array().unwrap();
    let length = interval[1].as_f64().unwrap() - interval[0].as_f64().unwrap();
    assert!((0.2..1.0).contains(&length), "contact {interval:?}");
    assert_eq!(adaptive["rejected_samples"], 0);
}

/// Beyond the thesis: the 6-D PUMA identifies its payload and tracks the
/// target force far better than the conventional law without it.
#[test]
fn puma_impedance_identifies_the_payload_and_tracks_force() {
    let outcome = PumaImpedance::default().run().unwrap();
    let adaptive = entry(&outcome, "algorithm_3_2");
    let wrong = entry(&outcome, "conventional_no_payload");
    assert!((number(&adaptive["final_estimates"], "payload") - 2.0).abs() < 0.05);
    assert!(
        number(&adaptive, "sustained_contact_force_rms_error_N")
            < 0.3 * number(&wrong, "sustained_contact_force_rms_error_N")
    );
    assert!(number(&adaptive, "max_orientation_error_deg") < 2.0);
    assert_eq!(adaptive["rejected_samples"], 0);
}
