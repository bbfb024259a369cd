//! `dynreg info`: what the model reader made of a file.

use dynreg_codegen::Model;
use dynreg_codegen::base_parameters::base_parameters;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::sanitize::display as d;

use crate::ModelArgs;

pub fn run(args: &ModelArgs, base: bool) -> Result<(), String> {
    let model = args.load()?;
    print_header(&model);
    print_joints(&model);
    print_bodies(&model);
    let layout = ParamLayout::new(ParamKind::Ten, model.has_drive_terms());
    print_parameters(&model, layout);
    if base {
        print_base(&model, layout)?;
    }
    print_warnings(&model);
    Ok(())
}

/// Name, content hash, gravity and the number of joints and coordinates.
fn print_header(model: &Model) {
    say!(
        "model {} (content hash {})",
        d(&model.name),
        model.content_hash
    );
    say!(
        "gravity [{}, {}, {}] m/s², {} moving joints",
        model.gravity.x,
        model.gravity.y,
        model.gravity.z,
        model.dof()
    );
    if model.has_mimic() {
        say!(
            "{} coordinates (mimic joints follow their masters and have no row)",
            model.nq()
        );
    }
}

/// Every moving joint in row order, with its mimic coupling and drive terms.
fn print_joints(model: &Model) {
    say!(
        "\njoints (row order of every regressor: depth first, a link's child joints by name, as Pinocchio/KDL/RBDL):"
    );
    let coupling = model.coupling();
    for (i, j) in model.joints.iter().enumerate() {
        let parent = j
            .parent
            .map_or(format!("base '{}'", d(&model.base.name)), |p| {
                format!("'{}'", d(&model.bodies[p].name))
            });
        let a = j.axis.into_inner();
        say!(
            "  {i:2} {:<20} {:<9} axis [{:.6}, {:.6}, {:.6}]  parent {parent}  carries '{}'",
            d(&j.name),
            j.kind.as_str(),
            a.x,
            a.y,
            a.z,
            d(&model.bodies[i].name)
        );
        if let Some(m) = &j.mimic {
            let c = coupling[i];
            say!(
                "     mimic of '{}' (q = {} · q_{} + {}), row {} of the regressor",
                d(&m.master),
                c.multiplier,
                c.coordinate,
                c.offset,
                c.coordinate
            );
        }
        if j.rotor_inertia != 0.0 || j.viscous != 0.0 || j.coulomb != 0.0 {
            say!(
                "     rotor inertia {}, viscous {}, Coulomb {}",
                j.rotor_inertia,
                j.viscous,
                j.coulomb
            );
        }
    }
}

/// The base body and every body, with what was merged into it.
fn print_bodies(model: &Model) {
    say!("\nbodies:");
    for body in std::iter::once(&model.base).chain(&model.bodies) {
        let b = &body.inertia;
        say!(
            "  {:<20} mass {:.6} kg, COM [{:.6}, {:.6}, {:.6}]",
            d(&body.name),
            b.mass,
            b.com.x,
            b.com.y,
            b.com.z
        );
        for m in &body.merged {
            match m.locked_at {
                Some(v) => say!(
                    "     merged '{}' (joint '{}' locked at {v})",
                    d(&m.link),
                    d(&m.via_joint)
                ),
                None => say!(
                    "     merged '{}' (through '{}')",
                    d(&m.link),
                    d(&m.via_joint)
                ),
            }
        }
    }
}

/// The full parameter vector's names and nominal values.
fn print_parameters(model: &Model, layout: ParamLayout) {
    say!(
        "\nparameters (10 per body{}):",
        if layout.drive {
            ", then rotor inertia and friction per joint"
        } else {
            ""
        }
    );
    for (name, value) in layout.names(model).iter().zip(layout.nominal(model).iter()) {
        say!("  {:<28} {value:.9}", d(name));
    }
}

fn print_warnings(model: &Model) {
    if model.warnings.is_empty() {
        say!("\nno warnings");
    } else {
        say!("\nwarnings:");
        for w in &model.warnings {
            say!("  {}", d(w));
        }
    }
}

/// The base parameters (exact regrouping rules, then the numerical
/// method, `codegen::base_parameters`).
fn print_base(model: &Model, layout: ParamLayout) -> Result<(), String> {
    let base = base_parameters(model, layout, 0)?;
    let numerical = base.exact.iter().filter(|e| !**e).count();
    say!(
        "\nbase parameters: {} of {} (exact regrouping rules, then the regressor stacked over {} states, Gram–Schmidt with column-norm pivoting on columns scaled to unit norm (ties to the larger column), dependent below {:e} of a column's own norm; {} regrouped by least squares, marked ~):",
        base.independent.len(),
        layout.count(model),
        base.states,
        dynreg_codegen::base_parameters::TOLERANCE,
        numerical
    );
    for (name, exact) in base.names.iter().zip(&base.exact) {
        say!("  {}{}", if *exact { "" } else { "~ " }, d(name));
    }
    let names = layout.names(model);
    let zero: Vec<String> = base.zero.iter().map(|&c| d(&names[c])).collect();
    say!(
        "identifiably zero ({}): {}",
        zero.len(),
        if zero.is_empty() {
            "none".into()
        } else {
            zero.join(", ")
        }
    );
    Ok(())
}
