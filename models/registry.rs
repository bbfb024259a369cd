// The one list of generated modules, read by `build.rs` (generation),
// `generated/lib.rs` (the `pub mod`s) and `tests/generated.rs` (a check of
// every module against the oracle). Each includer defines `registry!`.
//
// module: "model file in models/", parameters per body, scalar, form, drive
// columns, column policy (Default: full for recursive, nonzero for closed);
registry! {
    /// PUMA 560 (thesis Tables 2.1, 2.2), 10 parameters per body, f64.
    puma560: "puma560.toml", Ten, F64, Recursive, drive = false, columns = Default;
    /// PUMA 560 in f32.
    puma560_f32: "puma560.toml", Ten, F32, Recursive, drive = false, columns = Default;
    /// PUMA 560 with the thesis's 16 parameters per body.
    puma560_p16: "puma560.toml", Sixteen, F64, Recursive, drive = false, columns = Default;
    /// PUMA 560 with rotor-inertia and friction columns.
    puma560_drive: "puma560.toml", Ten, F64, Recursive, drive = true, columns = Default;
    /// The 2-DOF arm of the worked example (thesis §2.3.5).
    worked_example_2dof: "worked_example_2dof.toml", Ten, F64, Recursive, drive = false, columns = Default;
    /// The 2-DOF arm of the impedance simulation (thesis §3.7).
    impedance_2dof: "impedance_2dof.toml", Ten, F64, Recursive, drive = false, columns = Default;
    /// The 4-DOF arm of case study 2.3.10.
    case_study_4dof: "case_study_4dof.toml", Ten, F64, Recursive, drive = false, columns = Default;
    /// PUMA 560 joints 2, 3, 5 as a planar arm (Tables 3.1, 3.2).
    puma_planar_235: "puma_planar_235.toml", Ten, F64, Recursive, drive = false, columns = Default;
    /// The planar PUMA with rotor inertia and viscous friction (Table 3.2),
    /// the model of the §3.8 experiment.
    puma_planar_235_drive: "puma_planar_235.toml", Ten, F64, Recursive, drive = true, columns = Default;
    /// The 3-DOF vertical planar arm of the Chapter 4 experiments.
    planar_3dof: "planar_3dof.toml", Ten, F64, Recursive, drive = false, columns = Default;
    /// A 7-DOF arm with KUKA LBR iiwa-like geometry (benchmarks, tests).
    kuka_like_7dof: "kuka_like_7dof.urdf", Ten, F64, Recursive, drive = false, columns = Default;
    /// The 7-DOF arm in f32 (firmware benchmarks, the f32 error bound).
    kuka_like_7dof_f32: "kuka_like_7dof.urdf", Ten, F32, Recursive, drive = false, columns = Default;
    /// A 3-DOF arm with a mimic wrist and a mimic gripper finger (folded:
    /// 3 coordinates), with drive columns.
    gripper_mimic: "gripper_mimic.urdf", Ten, F64, Recursive, drive = true, columns = Default;
    /// PUMA 560, closed (Lagrangian) form, identically zero columns dropped.
    puma560_closed: "puma560.toml", Ten, F64, Closed, drive = false, columns = Default;
    /// Worked example, closed form.
    worked_example_2dof_closed: "worked_example_2dof.toml", Ten, F64, Closed, drive = false, columns = Default;
    /// Impedance 2-DOF arm, closed form.
    impedance_2dof_closed: "impedance_2dof.toml", Ten, F64, Closed, drive = false, columns = Default;
    /// Case study 4-DOF arm, closed form.
    case_study_4dof_closed: "case_study_4dof.toml", Ten, F64, Closed, drive = false, columns = Default;
    /// PUMA 560 in base parameters (36 of 60), `BASE_MAP` gives `θ_b = K θ`.
    puma560_base: "puma560.toml", Ten, F64, Recursive, drive = false, columns = Base;
    /// PUMA 560 in base parameters, nominally zero ones dropped.
    puma560_base_reduced: "puma560.toml", Ten, F64, Recursive, drive = false, columns = BaseReduced;
    /// PUMA joints 2, 3, 5, closed form.
    puma_planar_235_closed: "puma_planar_235.toml", Ten, F64, Closed, drive = false, columns = Default;
}
