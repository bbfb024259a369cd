//! The generated `checked` functions of every shipped module, plain and
//! `_with_trig`, and `checked::joint_trig`: with finite
//! inputs they return `Ok` and exactly what the plain function writes; a
//! NaN or an infinity at any entry of any input is reported by argument and
//! index with the outputs untouched; finite inputs that overflow are
//! reported at the first non-finite output entry the plain function wrote.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// What a `checked` function reported, the same for every module's own
/// `NonFinite`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Found {
    Input(&'static str, usize),
    Output(&'static str, usize),
}

/// A scalar of the generated code.
trait Scalar: Copy + PartialEq + std::fmt::Debug {
    /// Written into every output before a call, to see what was written.
    const SENTINEL: Self;
    /// An input large enough that products overflow.
    const HUGE: Self;
    const BAD: [Self; 3];
    fn of(x: f64) -> Self;
    fn finite(self) -> bool;
}

macro_rules! scalar {
    ($t:ty, $huge:expr) => {
        impl Scalar for $t {
            const SENTINEL: Self = 7.25;
            const HUGE: Self = $huge;
            const BAD: [Self; 3] = [<$t>::NAN, <$t>::INFINITY, <$t>::NEG_INFINITY];
            fn of(x: f64) -> Self {
                x as $t
            }
            fn finite(self) -> bool {
                self.is_finite()
            }
        }
    };
}
scalar!(f64, 1e300);
scalar!(f32, 1e37);

/// An output array: filled with one value, read back row-major.
trait Array<T> {
    fn filled(value: T) -> Self;
    fn flat(&self) -> Vec<T>;
}

macro_rules! arrays {
    ($t:ty) => {
        impl<const N: usize> Array<$t> for [$t; N] {
            fn filled(value: $t) -> Self {
                [value; N]
            }
            fn flat(&self) -> Vec<$t> {
                self.to_vec()
            }
        }
        impl<const C: usize, const R: usize> Array<$t> for [[$t; C]; R] {
            fn filled(value: $t) -> Self {
                [[value; C]; R]
            }
            fn flat(&self) -> Vec<$t> {
                self.as_flattened().to_vec()
            }
        }
    };
}
arrays!(f64);
arrays!(f32);

type Outputs<T> = Vec<(&'static str, Vec<T>)>;

/// One generated function: its inputs' names in parameter order, and a
/// call of its `checked` and its plain form on the same inputs.
struct Case<T> {
    name: &'static str,
    inputs: &'static [&'static str],
    #[allow(clippy::type_complexity)]
    call: Box<dyn Fn(&[Vec<T>]) -> (Option<Found>, Outputs<T>, Outputs<T>)>,
}

macro_rules! case {
    ($m:ident, $f:ident, [$($i:ident),*], [$($o:ident: $shape:ty),*]) => {
        Case {
            name: stringify!($f),
            inputs: &[$(stringify!($i)),*],
            call: Box::new(|args| {
                let mut args = args.iter();
                $(let $i = args.next().unwrap().as_slice().try_into().unwrap();)*
                $(let mut $o = <$shape>::filled(Scalar::SENTINEL);)*
                let found = match dynreg::$m::checked::$f($(&$i,)* $(&mut $o),*) {
                    Ok(()) => None,
                    Err(dynreg::$m::NonFinite::Input { argument, index }) => {
                        Some(Found::Input(argument, index))
                    }
                    Err(dynreg::$m::NonFinite::Output { argument, index }) => {
                        Some(Found::Output(argument, index))
                    }
                };
                let checked = vec![$((stringify!($o), $o.flat())),*];
                $(let mut $o = <$shape>::filled(Scalar::SENTINEL);)*
                dynreg::$m::$f($(&$i,)* $(&mut $o),*);
                (found, checked, vec![$((stringify!($o), $o.flat())),*])
            }),
        }
    };
}

/// A function's two cases: its plain form and its `_with_trig` form (the
/// sines and cosines given first, arbitrary values here: the check is of
/// the wrapper, which compares with the plain `_with_trig` function).
macro_rules! both {
    ($m:ident, $f:ident, $ft:ident, [$($i:ident),*], [$($o:ident: $shape:ty),*]) => {
        [
            case!($m, $f, [$($i),*], [$($o: $shape),*]),
            case!($m, $ft, [sin, cos, $($i),*], [$($o: $shape),*]),
        ]
    };
}

/// The functions every module has, and `joint_trig`.
macro_rules! common_cases {
    ($m:ident, $t:ty) => {{
        use dynreg::$m::{DOF, NNZ, NUM_PARAMS};
        type V = [$t; DOF];
        type Y = [[$t; NUM_PARAMS]; DOF];
        type P = [$t; NUM_PARAMS];
        let pairs = vec![
            both!($m, regressor, regressor_with_trig, [q, qd, qdd], [y: Y]),
            both!(
                $m,
                regressor_transpose_times,
                regressor_transpose_times_with_trig,
                [q, qd, qdd, s],
                [out: P]
            ),
            both!(
                $m,
                slotine_li_regressor,
                slotine_li_regressor_with_trig,
                [q, qd, qd_ref, qdd_ref],
                [y: Y]
            ),
            both!(
                $m,
                slotine_li_torque_and_transpose_times,
                slotine_li_torque_and_transpose_times_with_trig,
                [q, qd, qd_ref, qdd_ref, theta, s],
                [tau: V, out: P]
            ),
            both!(
                $m,
                inverse_dynamics,
                inverse_dynamics_with_trig,
                [q, qd, qdd, theta],
                [tau: V]
            ),
            both!($m, gravity, gravity_with_trig, [q, theta], [g: V]),
            both!(
                $m,
                regressor_nonzero,
                regressor_nonzero_with_trig,
                [q, qd, qdd],
                [y: [$t; NNZ]]
            ),
            both!(
                $m,
                inverse_dynamics_and_transpose_times,
                inverse_dynamics_and_transpose_times_with_trig,
                [q, qd, qdd, theta, s],
                [tau: V, out: P]
            ),
            both!(
                $m,
                mass_matrix,
                mass_matrix_with_trig,
                [q, theta],
                [h: [[$t; DOF]; DOF]]
            ),
        ];
        let joint_trig = case!($m, joint_trig, [q], [sin: V, cos: V]);
        pairs.into_iter().flatten().chain([joint_trig]).collect::<Vec<_>>()
    }};
}

/// The task-space functions of modules with a tool frame.
macro_rules! tool_cases {
    ($m:ident, $t:ty) => {{
        use dynreg::$m::DOF;
        type J = [[$t; DOF]; 6];
        type R = [[$t; 3]; 3];
        let pairs = vec![
            both!($m, tool_pose, tool_pose_with_trig, [q], [p: [$t; 3], r: R]),
            both!($m, tool_jacobian, tool_jacobian_with_trig, [q], [j: J]),
            both!(
                $m,
                tool_bias_acceleration,
                tool_bias_acceleration_with_trig,
                [q, qd],
                [a: [$t; 6]]
            ),
            both!(
                $m,
                tool_jacobian_derivative,
                tool_jacobian_derivative_with_trig,
                [q, qd],
                [jd: J]
            ),
            both!(
                $m,
                tool_jacobian_transpose_times,
                tool_jacobian_transpose_times_with_trig,
                [q, w],
                [tau: [$t; DOF]]
            ),
            both!(
                $m,
                tool_kinematics,
                tool_kinematics_with_trig,
                [q, qd],
                [p: [$t; 3], r: R, j: J, jd: J]
            ),
        ];
        pairs.into_iter().flatten().collect::<Vec<_>>()
    }};
}

fn length(input: &str, dof: usize, params: usize) -> usize {
    match input {
        "theta" => params,
        "w" => 6,
        _ => dof,
    }
}

/// Every case of one module through the three checks; returns how many
/// overflows were reported past an output's first entry, so that the
/// caller can see the output scan taken.
fn check_cases<T: Scalar>(module: &str, cases: &[Case<T>], dof: usize, params: usize) -> usize {
    let mut rng = StdRng::seed_from_u64(12);
    let mut overflows = 0;
    for case in cases {
        let what = format!("{module}::checked::{}", case.name);
        let lens: Vec<usize> = case.inputs.iter().map(|i| length(i, dof, params)).collect();
        let random = |rng: &mut StdRng| -> Vec<Vec<T>> {
            lens.iter()
                .map(|&n| (0..n).map(|_| T::of(rng.random_range(-2.0..2.0))).collect())
                .collect()
        };
        for _ in 0..20 {
            let (found, checked, plain) = (case.call)(&random(&mut rng));
            assert_eq!(found, None, "{what}: finite inputs");
            assert_eq!(checked, plain, "{what}: not what the plain function writes");
        }
        for (arg, (&name, &n)) in case.inputs.iter().zip(&lens).enumerate() {
            for index in 0..n {
                let mut inputs = random(&mut rng);
                inputs[arg][index] = T::BAD[index % 3];
                let (found, checked, _) = (case.call)(&inputs);
                assert_eq!(found, Some(Found::Input(name, index)), "{what}");
                let untouched = checked.iter().flat_map(|(_, v)| v);
                assert!(
                    untouched.into_iter().all(|&x| x == T::SENTINEL),
                    "{what}: wrote"
                );
            }
        }
        // Every input huge, then one entry at a time (so that overflows
        // start in later entries and rows too).
        let mut huge_inputs = vec![lens.iter().map(|&n| vec![T::HUGE; n]).collect()];
        for (arg, &n) in lens.iter().enumerate() {
            for index in 0..n {
                let mut inputs = random(&mut rng);
                inputs[arg][index] = T::HUGE;
                huge_inputs.push(inputs);
            }
        }
        for inputs in &huge_inputs {
            let (found, checked, plain) = (case.call)(inputs);
            let first = plain.iter().find_map(|(name, values)| {
                let index = values.iter().position(|x| !x.finite())?;
                Some(Found::Output(name, index))
            });
            assert_eq!(found, first, "{what}: huge inputs");
            let same = checked.iter().zip(&plain).all(|(a, b)| {
                a.1.iter()
                    .zip(&b.1)
                    .all(|(x, y)| x == y || !x.finite() && !y.finite())
            });
            assert!(
                same,
                "{what}: huge inputs, outputs differ from the plain function's"
            );
            overflows += usize::from(matches!(first, Some(Found::Output(_, i)) if i > 0));
        }
    }
    overflows
}

/// One module's test: the common functions and the module's `$extra`
/// ones; at least one huge input must overflow.
macro_rules! check_module {
    ($m:ident, $t:ty, extra = [$($extra:ident),*]) => {
        #[test]
        fn $m() {
            use dynreg::$m::{DOF, NUM_PARAMS};
            let cases: Vec<_> = common_cases!($m, $t)
                .into_iter()
                $(.chain($extra!($m, $t)))*
                .collect();
            let overflows = check_cases(stringify!($m), &cases, DOF, NUM_PARAMS);
            assert!(overflows > 0, "no huge input overflowed: the output check is not exercised");
        }
    };
}

/// `coriolis_matrix`, in the closed-form modules.
macro_rules! coriolis_cases {
    ($m:ident, $t:ty) => {{
        use dynreg::$m::DOF;
        type C = [[$t; DOF]; DOF];
        Vec::from(both!($m, coriolis_matrix, coriolis_matrix_with_trig, [q, qd, theta], [c: C]))
    }};
}

// Every module of `models/registry.rs`; the gripper's tree has several
// leaves, so no tool frame.
macro_rules! registry {
    (@check gripper_mimic, $scalar:ident, $form:ident) => {
        check_module!(gripper_mimic, f64, extra = []);
    };
    (@check $module:ident, F64, Closed) => {
        check_module!($module, f64, extra = [tool_cases, coriolis_cases]);
    };
    (@check $module:ident, F64, Recursive) => {
        check_module!($module, f64, extra = [tool_cases]);
    };
    (@check $module:ident, F32, Recursive) => {
        check_module!($module, f32, extra = [tool_cases]);
    };
    ($($(#[$doc:meta])* $module:ident: $file:literal, $params:ident, $scalar:ident, $form:ident, drive = $drive:literal, columns = $columns:ident;)*) => {
        $(registry!(@check $module, $scalar, $form);)*
    };
}

include!("../models/registry.rs");
