//! Load distribution (Chapter 4) against independent computations on
//! random problems: least squares against its closed form, Algorithm 4.1's
//! optimum by its optimality conditions (finite differences of an objective
//! written independently) and against the exact min–max optimum by linear
//! programming ([4.29]: `t* ≤ |τ̄|_∞ ≤ n^{1/2p} t*`), Algorithm 4.2 against a
//! golden-section search, the threshold, warm starts, f32, refusals.

use dynreg_runtime::load_distribution::{DistributionError, Problem, Settings};
use microlp::{ComparisonOp, OptimizationDirection, Problem as Lp};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn random_problem<const K: usize, const N: usize, const M: usize>(
    rng: &mut StdRng,
) -> Problem<f64, K, N, M> {
    Problem {
        jacobians: std::array::from_fn(|_| {
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
        }),
        torques: std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-30.0..30.0))),
        bounds: std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(40.0..120.0))),
        load: std::array::from_fn(|_| rng.random_range(-60.0..60.0)),
    }
}

/// `τ̄` of every robot for the free variables `x` (λ_1 … λ_{K−1}), written
/// from [4.22]–[4.28] with nalgebra, independently of the runtime.
fn normalized<const K: usize, const N: usize, const M: usize>(
    problem: &Problem<f64, K, N, M>,
    x: &DVector<f64>,
) -> DVector<f64> {
    let lambda = |k: usize, j: usize| {
        if k + 1 < K {
            x[k * M + j]
        } else {
            1.0 - (0..K - 1).map(|l| x[l * M + j]).sum::<f64>()
        }
    };
    DVector::from_fn(K * N, |row, _| {
        let (k, i) = (row / N, row % N);
        let push: f64 = (0..M)
            .map(|j| problem.jacobians[k][j][i] * problem.load[j] * lambda(k, j))
            .sum();
        (problem.torques[k][i] + push) / problem.bounds[k][i]
    })
}

fn objective<const K: usize, const N: usize, const M: usize>(
    problem: &Problem<f64, K, N, M>,
    x: &DVector<f64>,
    p: i32,
) -> f64 {
    normalized(problem, x).iter().map(|t| t.powi(2 * p)).sum()
}

fn flatten<const K: usize, const M: usize>(lambda: &[[f64; M]; K]) -> DVector<f64> {
    DVector::from_fn((K - 1) * M, |a, _| lambda[a / M][a % M])
}

/// The exact min–max optimum `min |τ̄|_∞` by linear programming.
fn lp_optimum<const K: usize, const N: usize, const M: usize>(
    problem: &Problem<f64, K, N, M>,
) -> f64 {
    let mut lp = Lp::new(OptimizationDirection::Minimize);
    let t = lp.add_var(1.0, (0.0, f64::INFINITY));
    let x: Vec<_> = (0..(K - 1) * M)
        .map(|_| lp.add_var(0.0, (f64::NEG_INFINITY, f64::INFINITY)))
        .collect();
    // τ̄ is affine in x: τ̄ = c + A x; A's columns from unit steps.
    let zero = DVector::zeros((K - 1) * M);
    let c = normalized(problem, &zero);
    let columns: Vec<DVector<f64>> = (0..(K - 1) * M)
        .map(|a| {
            let mut e = zero.clone();
            e[a] = 1.0;
            normalized(problem, &e) - &c
        })
        .collect();
    for row in 0..K * N {
        let mut terms: Vec<_> = x
            .iter()
            .enumerate()
            .map(|(a, v)| (*v, columns[a][row]))
            .collect();
        terms.push((t, -1.0));
        lp.add_constraint(&terms, ComparisonOp::Le, -c[row]);
        let mut terms: Vec<_> = x
            .iter()
            .enumerate()
            .map(|(a, v)| (*v, -columns[a][row]))
            .collect();
        terms.push((t, -1.0));
        lp.add_constraint(&terms, ComparisonOp::Le, c[row]);
    }
    lp.solve().unwrap().into_solution().unwrap().objective()
}

fn settings(p: u32) -> Settings<f64> {
    Settings {
        p,
        epsilon: 0.0,
        mu: 0.0,
        tolerance: 1e-10,
        max_iterations: 100,
    }
}

fn check_newton<const K: usize, const N: usize, const M: usize>(seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    for _ in 0..20 {
        let problem = random_problem::<K, N, M>(&mut rng);
        let optimum = lp_optimum(&problem);
        for p in [2u32, 6, 10, 20] {
            let solution = problem.newton(&settings(p), None).unwrap();
            assert!(
                solution.converged,
                "p = {p}: {} iterations",
                solution.iterations
            );
            let x = flatten(&solution.lambda);
            // Σλ = e.
            for j in 0..M {
                let total: f64 = (0..K).map(|k| solution.lambda[k][j]).sum();
                assert!((total - 1.0).abs() < 1e-12);
            }
            // Optimality: the objective's finite-difference gradient vanishes.
            let sigma = normalized(&problem, &x).amax();
            let scaled = |x: &DVector<f64>| {
                objective(&problem, &(x.clone()), p as i32) / sigma.powi(2 * p as i32)
            };
            for a in 0..x.len() {
                let h = 1e-6;
                let (mut plus, mut minus) = (x.clone(), x.clone());
                plus[a] += h;
                minus[a] -= h;
                let slope = (scaled(&plus) - scaled(&minus)) / (2.0 * h);
                assert!(
                    slope.abs() < 1e-5 * (1.0 + scaled(&x)),
                    "p = {p}: ∂v/∂x{a} = {slope}"
                );
            }
            // [4.29] against the LP optimum.
            let n = (K * N) as f64;
            assert!(
                solution.normalized_max >= optimum * (1.0 - 1e-7),
                "{} < LP {optimum}",
                solution.normalized_max
            );
            assert!(
                solution.normalized_max <= optimum * n.powf(1.0 / (2.0 * p as f64)) * (1.0 + 1e-7)
            );
            assert!((solution.normalized_max - sigma).abs() < 1e-12 * sigma.max(1.0));
        }
    }
}

#[test]
fn newton_is_optimal_for_two_robots() {
    check_newton::<2, 3, 3>(1);
    check_newton::<2, 6, 6>(2);
}

#[test]
fn newton_is_optimal_for_three_and_four_robots() {
    check_newton::<3, 3, 3>(3);
    check_newton::<4, 6, 3>(4);
}

#[test]
fn least_squares_matches_its_closed_form() {
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..50 {
        let problem = random_problem::<3, 4, 3>(&mut rng);
        let solution = problem.least_squares().unwrap();
        let zero = DVector::zeros(6);
        let r = normalized(&problem, &zero);
        let q = DMatrix::from_fn(12, 6, |row, a| {
            let mut e = zero.clone();
            e[a] = 1.0;
            normalized(&problem, &e)[row] - r[row]
        });
        let expected = q.svd(true, true).solve(&(-&r), 1e-14).unwrap();
        let got = flatten(&solution.lambda);
        assert!(
            (&got - &expected).amax() < 1e-8 * expected.amax().max(1.0),
            "{got} vs {expected}"
        );
        let equal = problem.equal_split().unwrap();
        assert!(
            objective(&problem, &got, 1) <= objective(&problem, &flatten(&equal.lambda), 1) + 1e-9
        );
    }
}

#[test]
fn scalar_search_matches_golden_section() {
    let mut rng = StdRng::seed_from_u64(6);
    for _ in 0..50 {
        let problem = random_problem::<2, 3, 3>(&mut rng);
        for p in [1u32, 6, 11] {
            let cold = problem.scalar(p, None, 1e-12, 100).unwrap();
            assert!(cold.converged);
            let value = |l: f64| objective(&problem, &DVector::from_element(3, l), p as i32);
            let (mut lo, mut hi) = (-50.0, 50.0);
            let ratio = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..200 {
                let (a, b) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
                if value(a) < value(b) { hi = b } else { lo = a }
            }
            let expected = 0.5 * (lo + hi);
            assert!(
                (cold.lambda[0][0] - expected).abs() < 1e-6 * (1.0 + expected.abs()),
                "p {p}: {} vs {expected}",
                cold.lambda[0][0]
            );
            let warm = problem
                .scalar(p, Some(cold.lambda[0][0] + 0.003), 1e-12, 100)
                .unwrap();
            assert!((warm.lambda[0][0] - cold.lambda[0][0]).abs() < 1e-9);
            assert!(
                warm.iterations <= 6,
                "warm start: {} iterations (cold {})",
                warm.iterations,
                cold.iterations
            );
        }
    }
}

#[test]
fn threshold_splits_small_components_equally() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut problem = random_problem::<3, 4, 3>(&mut rng);
    problem.load[1] = 4.0;
    let solution = problem
        .newton(
            &Settings {
                epsilon: 15.0,
                ..settings(6)
            },
            None,
        )
        .unwrap();
    for k in 0..3 {
        assert!((solution.lambda[k][1] - 1.0 / 3.0).abs() < 1e-15);
    }
    problem.load[2] = 0.0;
    let solution = problem.newton(&settings(6), None).unwrap();
    assert!(solution.converged);
    assert!((solution.lambda[0][2] - 1.0 / 3.0).abs() < 1e-15);
}

#[test]
fn warm_start_converges_faster_to_the_same_optimum() {
    let mut rng = StdRng::seed_from_u64(8);
    for _ in 0..20 {
        let problem = random_problem::<2, 6, 6>(&mut rng);
        let cold = problem.newton(&settings(6), None).unwrap();
        let mut nearby = problem;
        nearby.load[0] *= 1.01;
        let reference = nearby.newton(&settings(6), None).unwrap();
        let warm = nearby.newton(&settings(6), Some(&cold.lambda)).unwrap();
        assert!((flatten(&warm.lambda) - flatten(&reference.lambda)).amax() < 1e-6);
        assert!(warm.iterations <= reference.iterations);
    }
}

#[test]
fn f32_agrees_with_f64_and_p_20_does_not_overflow() {
    let mut rng = StdRng::seed_from_u64(9);
    for _ in 0..20 {
        let problem = random_problem::<2, 6, 3>(&mut rng);
        let p64 = problem.newton(&settings(20), None).unwrap();
        let f = |x: f64| x as f32;
        let problem32 = Problem {
            jacobians: problem.jacobians.map(|r| r.map(|c| c.map(f))),
            torques: problem.torques.map(|r| r.map(f)),
            bounds: problem.bounds.map(|r| r.map(f)),
            load: problem.load.map(f),
        };
        let s32 = Settings {
            p: 20,
            epsilon: 0.0f32,
            mu: 0.0,
            tolerance: 1e-4,
            max_iterations: 100,
        };
        let p32 = problem32.newton(&s32, None).unwrap();
        assert!(p32.scaled_objective.is_finite());
        assert!(
            (f64::from(p32.normalized_max) - p64.normalized_max).abs() < 1e-3 * p64.normalized_max,
            "f32 {} ({} iterations, converged {}) vs f64 {}",
            p32.normalized_max,
            p32.iterations,
            p32.converged,
            p64.normalized_max
        );
    }
}

#[test]
fn bad_problems_are_refused() {
    let mut rng = StdRng::seed_from_u64(10);
    let mut problem = random_problem::<2, 3, 3>(&mut rng);
    problem.bounds[1][2] = 0.0;
    assert_eq!(
        problem.newton(&settings(6), None),
        Err(DistributionError::BadBound(1))
    );
    let mut problem = random_problem::<2, 3, 3>(&mut rng);
    problem.load[0] = f64::NAN;
    assert_eq!(
        problem.least_squares(),
        Err(DistributionError::NonFiniteInput)
    );
    let one = random_problem::<1, 3, 3>(&mut rng);
    assert_eq!(one.equal_split(), Err(DistributionError::TooFewRobots));
    let problem = random_problem::<2, 3, 3>(&mut rng);
    assert_eq!(
        problem.newton(
            &Settings {
                p: 0,
                ..settings(6)
            },
            None
        ),
        Err(DistributionError::BadSettings)
    );
}

/// Finite values whose products overflow: every method refuses to return
/// infinite torques instead of passing them on.
#[test]
fn overflowing_problems_are_refused() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut problem = random_problem::<2, 3, 3>(&mut rng);
    problem.load = [1e308; 3];
    problem.bounds = [[1e-300; 3]; 2];
    assert!(problem.validate().is_ok());
    let refused = Err(DistributionError::NonFiniteOutput);
    assert_eq!(problem.newton(&settings(6), None), refused);
    assert_eq!(problem.least_squares(), refused);
    assert_eq!(problem.equal_split(), refused);
    assert_eq!(problem.scalar(6, None, 1e-12, 100), refused);
}
