//! Property and statistical tests of `dgn_core::mvn` against nalgebra (f64) references.
//!
//! Notation: `u = 2⁻²⁴` is the f32 unit roundoff; burn computes in f32, references in f64 on the
//! *same f32-rounded inputs*, so input rounding is not an error source and every tolerance below
//! only has to cover the f32 arithmetic of the implementation.

use burn::tensor::{Device, Distribution, Tensor, TensorData};
use dgn_core::advanced::mvn::{self, reference, tril_len};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution as _, StandardNormal};

/// `cases` random cases; failures are saved beside this file (`mvn_props.proptest-regressions`)
/// and replayed first on the next run.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

const U32: f64 = f32::EPSILON as f64 / 2.0; // 2⁻²⁴
const U64: f64 = f64::EPSILON / 2.0;

fn dev() -> Device {
    Device::flex()
}

fn r32(v: f64) -> f64 {
    v as f32 as f64
}

fn t2(v: &[f64], shape: [usize; 2], device: &Device) -> Tensor<2> {
    let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
    Tensor::from_data(TensorData::new(v, shape), device)
}

fn t3(v: &[f64], shape: [usize; 3], device: &Device) -> Tensor<3> {
    let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
    Tensor::from_data(TensorData::new(v, shape), device)
}

fn host<const D: usize>(t: Tensor<D>) -> Vec<f64> {
    t.into_data().try_into_vec::<f32>().unwrap().into_iter().map(f64::from).collect()
}

fn mat(v: &[f64], d: usize) -> DMatrix<f64> {
    DMatrix::from_row_slice(d, d, v)
}

/// How off-diagonal entries scale with the diagonal, `Lᵢⱼ = cᵢⱼ · s(i, j)`, `cᵢⱼ ∈ [−1, 1]`.
#[derive(Debug, Clone, Copy)]
enum OffDiag {
    /// `s = 1`: raw network outputs, independent of the diagonal. With a tiny diagonal these are
    /// the genuinely ill-conditioned factors (entries of `L⁻¹` grow like `(1/Lᵢᵢ)ᵏ`).
    Raw,
    /// `s = Lᵢᵢ` (`L = D·U`): κ₂(L) up to ~1e5 from the diagonal spread alone.
    RowScaled,
    /// `s = √(Lᵢᵢ Lⱼⱼ)`.
    Geometric,
}

/// One test distribution: `L` (row-major, f32-representable), `μ`, and a point `x = μ + L z`.
#[derive(Debug, Clone)]
struct Case {
    d: usize,
    l: Vec<f64>,
    mu: Vec<f64>,
    x: Vec<f64>,
}

/// Diagonal `10^U(lo, hi)`, off-diagonals per `OffDiag`, `z ∈ [−3, 3]ᵈ`, `μ ∈ [−1, 1]ᵈ`.
fn case(d: usize, log10_diag: (f64, f64), off: OffDiag) -> impl Strategy<Value = Case> {
    let m = tril_len(d);
    (
        prop::collection::vec(log10_diag.0..=log10_diag.1, d),
        prop::collection::vec(-1.0f64..=1.0, m),
        prop::collection::vec(-1.0f64..=1.0, d),
        prop::collection::vec(-3.0f64..=3.0, d),
    )
        .prop_map(move |(logd, c, mu, z)| {
            let diag: Vec<f64> = logd.iter().map(|e| 10f64.powf(*e)).collect();
            let mut l = vec![0.0; d * d];
            for (k, (i, j)) in mvn::tril_indices(d).into_iter().enumerate() {
                l[i * d + j] = r32(if i == j {
                    diag[i]
                } else {
                    c[k] * match off {
                        OffDiag::Raw => 1.0,
                        OffDiag::RowScaled => diag[i],
                        OffDiag::Geometric => (diag[i] * diag[j]).sqrt(),
                    }
                });
            }
            let mu: Vec<f64> = mu.into_iter().map(r32).collect();
            let x = reference::sample_with_noise(&mu, &l, &z).into_iter().map(r32).collect();
            Case { d, l, mu, x }
        })
}

const FAMILIES: [OffDiag; 3] = [OffDiag::Raw, OffDiag::RowScaled, OffDiag::Geometric];

/// Any of the three families at dimension `d`, diagonal spanning 1e-3..1e2.
fn ill_conditioned_d(d: usize) -> impl Strategy<Value = Case> {
    (0..3usize).prop_flat_map(move |f| case(d, (-3.0, 2.0), FAMILIES[f]))
}

/// One ill-conditioned case at `d ∈ 1..=7`.
fn ill_conditioned() -> impl Strategy<Value = Case> {
    (1usize..=7).prop_flat_map(ill_conditioned_d)
}

/// A batch of 4 distinct ill-conditioned cases of one dimension `d ∈ 1..=7`.
fn ill_conditioned_batch() -> impl Strategy<Value = Vec<Case>> {
    (1usize..=7).prop_flat_map(|d| prop::collection::vec(ill_conditioned_d(d), 4))
}

/// Evaluates burn's `log_prob` on a batch of cases of one dimension.
fn burn_log_prob(cases: &[Case]) -> Vec<f64> {
    let (b, d, device) = (cases.len(), cases[0].d, dev());
    let cat =
        |f: fn(&Case) -> &Vec<f64>| cases.iter().flat_map(|c| f(c).clone()).collect::<Vec<_>>();
    let x = t2(&cat(|c| &c.x), [b, d], &device);
    let mu = t2(&cat(|c| &c.mu), [b, d], &device);
    let l = t3(&cat(|c| &c.l), [b, d, d], &device);
    host(mvn::log_prob(x, mu, l))
}

/// nalgebra's triangular solve, and the first-order f32 error bound of burn's result.
///
/// Forward substitution is backward stable: the computed `ẑ` solves `(L + δL) ẑ = r̂` with
/// `|δL| ≤ γ_{d+1} |L|` (Higham, Thm 8.5; the +1 is the division), and `r̂ = fl(x − μ)` has
/// `|r̂ − r| ≤ u |r| ≤ u |L| |z|`. Hence `|ẑ − z| ≤ (d+2) u · w`, `w = |L⁻¹| |L| |z|` (Skeel),
/// so `|‖ẑ‖² − ‖z‖²| ≤ (2‖z‖ + ‖δz‖) ‖δz‖ + d u ‖z‖²` (the last term: the sum of squares);
/// each `log Lᵢᵢ` carries ≤ 2 u |log Lᵢᵢ| (libm is < 1 ulp) plus its share of the sum; the
/// `(d/2) log 2π` constant and the final result are rounded once each. The bound is doubled to
/// cover second-order terms. It adapts to the conditioning: ~1e-6 relative for benign factors,
/// and honestly large where f32 cannot resolve `L⁻¹(x − μ)` at all.
fn triangular_reference(c: &Case) -> (f64, f64) {
    let d = c.d;
    let l = mat(&c.l, d);
    let r = DVector::from_iterator(d, c.x.iter().zip(&c.mu).map(|(x, m)| x - m));
    let z = l.solve_lower_triangular(&r).expect("nonsingular");
    let log_det: f64 = (0..d).map(|i| l[(i, i)].ln()).sum();
    let lp = -0.5 * z.norm_squared() - log_det - 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln();
    (lp, log_prob_error_bound(&l, &z, lp, U32))
}

/// The bound of [`triangular_reference`] for unit roundoff `u`.
fn log_prob_error_bound(l: &DMatrix<f64>, z: &DVector<f64>, lp: f64, u: f64) -> f64 {
    let d = z.len();
    let l_inv = l.clone().try_inverse().expect("nonsingular");
    let w = l_inv.abs() * (l.abs() * z.abs());
    let dz = (d + 2) as f64 * u * w.norm();
    let sum_abs_log: f64 = (0..d).map(|i| l[(i, i)].ln().abs()).sum();
    let half_d_ln2pi = 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln();
    2.0 * (0.5 * (2.0 * z.norm() + dz) * dz
        + d as f64 * u * z.norm_squared()
        + (d + 2) as f64 * u * sum_abs_log
        + u * (half_d_ln2pi + lp.abs()))
        + 1e-30
}

proptest! {
    #![proptest_config(config(256))]

    /// burn's log_prob equals nalgebra's `solve_lower_triangular` formula on ill-conditioned
    /// factors (diagonal 1e-3..1e2, three off-diagonal families, d = 1..7, batches of 4 distinct
    /// factors), within the derived f32 bound of [`triangular_reference`]. The backward error
    /// is also checked directly: the residual `|L ẑ − r|` is within `(d+2) u (|L||ẑ| + |r|)`
    /// componentwise, whatever the conditioning (this never becomes vacuous).
    #[test]
    fn log_prob_matches_nalgebra_triangular_solve(
        cases in ill_conditioned_batch()
    ) {
        let got = burn_log_prob(&cases);
        let d = cases[0].d;
        for (c, g) in cases.iter().zip(&got) {
            let (want, tol) = triangular_reference(c);
            prop_assert!((g - want).abs() <= tol, "log_prob {g} vs nalgebra {want}, tol {tol:e}, {c:?}");
        }
        // Backward error of the solve itself.
        let device = dev();
        let b = cases.len();
        let l = t3(&cases.iter().flat_map(|c| c.l.clone()).collect::<Vec<_>>(), [b, d, d], &device);
        let r: Vec<f64> = cases.iter().flat_map(|c| c.x.iter().zip(&c.mu).map(|(x, m)| r32(x - m)).collect::<Vec<_>>()).collect();
        let z = host(mvn::solve_lower_triangular(l, t2(&r, [b, d], &device)));
        for (k, c) in cases.iter().enumerate() {
            let lm = mat(&c.l, d);
            let zk = DVector::from_column_slice(&z[k * d..][..d]);
            let rk = DVector::from_column_slice(&r[k * d..][..d]);
            let resid = (&lm * &zk - &rk).abs();
            let scale = lm.abs() * zk.abs() + rk.abs();
            for i in 0..d {
                prop_assert!(resid[i] <= 2.0 * (d + 2) as f64 * U32 * scale[i] + 1e-37,
                    "row {i}: |Lz − r| = {:e} > bound {:e}", resid[i], scale[i]);
            }
        }
    }

    /// The same against the textbook density through nalgebra's **Cholesky of Σ = L Lᵀ**:
    /// `log p = −½ rᵀ Σ⁻¹ r − ½ log det Σ − (d/2) log 2π` with `Σ⁻¹ r` = `chol.solve(r)` and
    /// `log det Σ` = `chol.ln_determinant()`. This reference is itself inexact (Σ is formed and
    /// factored in f64), by at most ≈ `4 d u₆₄ κ₂(Σ) (‖z‖² + d)` (perturbation of `rᵀΣ⁻¹r` and of
    /// `log det` by `|δΣ| ≤ γ_d |L||Lᵀ|`), which is added to the f32 bound. Also checks that the
    /// Cholesky factor of `L Lᵀ` is `L` (uniqueness with a positive diagonal: the convention
    /// is `Σ = L Lᵀ`, not `Lᵀ L`).
    #[test]
    fn log_prob_matches_nalgebra_cholesky_of_sigma(c in ill_conditioned()) {
        let d = c.d;
        let l = mat(&c.l, d);
        let sv = l.singular_values();
        let kappa_sigma = (sv.max() / sv.min()).powi(2);
        // Beyond ~1e12 an f64 Σ = L Lᵀ no longer determines L (it may not even be numerically
        // positive definite): only the triangular-solve reference above is meaningful there.
        prop_assume!(kappa_sigma < 1e12);
        let sigma = &l * l.transpose();
        let chol = nalgebra::Cholesky::new(sigma.clone()).expect("Σ = L Lᵀ is SPD");
        let r = DVector::from_iterator(d, c.x.iter().zip(&c.mu).map(|(x, m)| x - m));
        let quad = r.dot(&chol.solve(&r));
        let want = -0.5 * quad - 0.5 * chol.ln_determinant()
            - 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln();
        let (_, tol32) = triangular_reference(&c);
        let z2 = l.solve_lower_triangular(&r).unwrap().norm_squared();
        let tol64 = 4.0 * d as f64 * U64 * kappa_sigma * (z2 + d as f64);
        let got = burn_log_prob(std::slice::from_ref(&c))[0];
        prop_assert!((got - want).abs() <= tol32 + tol64,
            "log_prob {got} vs Cholesky {want}: tol32 {tol32:e} tol64 {tol64:e} κ(Σ) {kappa_sigma:e}");
        if kappa_sigma < 1e8 {
            let back = chol.l();
            for i in 0..d {
                for j in 0..=i {
                    let e = (back[(i, j)] - l[(i, j)]).abs();
                    prop_assert!(e <= 1e-6 * l.norm(), "chol(LLᵀ) ≠ L at ({i},{j}): {e:e}");
                }
            }
        }
    }

    /// On benign factors (diagonal 0.1..10, row-scaled off-diagonals) the plain relative error is
    /// below 1e-5 — a fixed bar that the adaptive bound above cannot hide a sloppy
    /// implementation behind (the derived bound there is ≲ 3e-6).
    #[test]
    fn log_prob_relative_error_on_benign_factors(
        cases in (1usize..=7).prop_flat_map(|d| prop::collection::vec(case(d, (-1.0, 1.0), OffDiag::RowScaled), 4))
    ) {
        let got = burn_log_prob(&cases);
        for (c, g) in cases.iter().zip(&got) {
            let want = reference::log_prob(&c.x, &c.mu, &c.l);
            prop_assert!((g - want).abs() <= 1e-5 * want.abs().max(1.0), "{g} vs {want}");
        }
    }

    /// `Lᵢᵢ > 0` for every raw input: at least `1e-5` (in f32), at least the raw value itself
    /// (`softplus(x) > x`), finite for finite input, and +∞ → the raw value's bits on the
    /// off-diagonals, exact zeros above the diagonal.
    #[test]
    fn diagonal_is_always_positive(
        d in 1usize..=7,
        raw in prop::collection::vec(
            prop_oneof![
                prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO,
                -1e4f32..1e4,
                Just(f32::NEG_INFINITY),
                Just(-f32::MAX),
                Just(f32::MAX),
            ],
            28,
        )
    ) {
        let m = tril_len(d);
        let raw = &raw[..m];
        let t = Tensor::<2>::from_data(TensorData::new(raw.to_vec(), [1, m]), &dev());
        let l: Vec<f32> = mvn::scale_tril(t).into_data().try_into_vec().unwrap();
        for (k, (i, j)) in mvn::tril_indices(d).into_iter().enumerate() {
            let v = l[i * d + j];
            if i == j {
                // ≥ 1e-5 (up to f32 rounding of the 1e-5) implies > 0.
                prop_assert!(
                    v.is_finite() && v >= 1e-5f32 * (1.0 - 1e-6),
                    "L[{i}][{i}] = {v} from {}",
                    raw[k]
                );
                prop_assert!(v >= raw[k], "softplus(x) + ε < x: {v} < {}", raw[k]);
            } else {
                prop_assert_eq!(v.to_bits(), raw[k].to_bits());
            }
        }
        for i in 0..d {
            for j in i + 1..d {
                prop_assert_eq!(l[i * d + j], 0.0);
            }
        }
    }
}

/// Central finite differences of the f64 reference NLL w.r.t. every raw output and mean entry,
/// with step `h = 1e-6·max(1, |θ|)`, each with a bound on its own error.
///
/// Rows of the batch are independent (`∂NLL/∂rawₙ = −(1/b) ∂ log pₙ/∂rawₙ`), so each row is
/// differenced on its own term: differencing the batch mean would add the other rows' f64
/// rounding, `u₆₄ |NLL| / h`, which for an ill-conditioned row swamps a benign row's gradient.
/// The FD error bound is `|FD(h) − FD(2h)|` (≈ 3× the `h² f‴/6` truncation) plus `2 ε_f / h`,
/// `ε_f` = the first-order f64 evaluation bound of the term ([`log_prob_error_bound`] at `u₆₄`).
fn fd_gradient(raw: &[f64], mu: &[f64], x: &[f64], d: usize) -> [Vec<(f64, f64)>; 2] {
    let (m, b) = (tril_len(d), x.len() / d);
    let (mut g_raw, mut g_mu) = (Vec::new(), Vec::new());
    for n in 0..b {
        let xn = &x[n * d..][..d];
        let term = |raw_n: &[f64], mu_n: &[f64]| {
            -reference::log_prob(xn, mu_n, &reference::scale_tril(raw_n)) / b as f64
        };
        let (raw_n, mu_n) = (&raw[n * m..][..m], &mu[n * d..][..d]);
        let l = mat(&reference::scale_tril(raw_n), d);
        let r = DVector::from_iterator(d, (0..d).map(|i| xn[i] - mu_n[i]));
        let z = l.solve_lower_triangular(&r).expect("nonsingular");
        let eps_f = log_prob_error_bound(&l, &z, term(raw_n, mu_n) * b as f64, U64) / b as f64;
        let diff = |v: &[f64], k: usize, eval: &dyn Fn(&[f64]) -> f64| {
            let at = |h: f64| {
                let (mut p, mut q) = (v.to_vec(), v.to_vec());
                p[k] += h;
                q[k] -= h;
                (eval(&p) - eval(&q)) / (2.0 * h)
            };
            let h = 1e-6 * v[k].abs().max(1.0);
            let (g, g2) = (at(h), at(2.0 * h));
            (g, (g - g2).abs() + 2.0 * eps_f / h)
        };
        g_raw.extend((0..m).map(|k| diff(raw_n, k, &|r| term(r, mu_n))));
        g_mu.extend((0..d).map(|k| diff(mu_n, k, &|v| term(raw_n, v))));
    }
    [g_raw, g_mu]
}

/// First-order f32 error bound of burn's NLL gradient, per entry of `raw` and `μ`.
///
/// With `z = L⁻¹ r` and `v = L⁻ᵀ z`, `∂(−log p)/∂Lᵢⱼ = −vᵢ zⱼ + δᵢⱼ / Lᵢᵢ` (lower triangle) and
/// `∂(−log p)/∂μ = −v`; autodiff of the forward substitution computes `v` by the transposed
/// (back) substitution, also backward stable. So with `γ = (d+4) u` (the +2 over the solve
/// covers the f32 softplus in `L`), `δz ≤ γ |L⁻¹||L||z|` and
/// `δv ≤ |L⁻ᵀ| δz + γ |L⁻ᵀ||Lᵀ||v|`, giving
/// `δ(∂/∂Lᵢⱼ) ≤ δvᵢ |zⱼ| + |vᵢ| δzⱼ + 2u |vᵢ zⱼ| + δᵢⱼ 2u / Lᵢᵢ`, times `sigmoid(rawᵢᵢ)` on the
/// diagonal (`dL/draw`), all divided by the batch size (the mean). Like the log-density bound
/// it adapts to the conditioning of each factor.
fn gradient_bound(raw: &[f64], mu: &[f64], x: &[f64], d: usize) -> [Vec<f64>; 2] {
    let (m, b) = (tril_len(d), x.len() / d);
    let gamma = (d + 4) as f64 * U32;
    let (mut e_raw, mut e_mu) = (vec![0.0; b * m], vec![0.0; b * d]);
    for n in 0..b {
        let raw_n = &raw[n * m..][..m];
        let l = mat(&reference::scale_tril(raw_n), d);
        let r = DVector::from_iterator(d, (0..d).map(|i| x[n * d + i] - mu[n * d + i]));
        let l_inv = l.clone().try_inverse().expect("nonsingular");
        let z = &l_inv * &r;
        let v = l_inv.transpose() * &z;
        let dz = gamma * (l_inv.abs() * (l.abs() * z.abs()));
        let dv = l_inv.transpose().abs() * &dz
            + gamma * (l_inv.transpose().abs() * (l.transpose().abs() * v.abs()));
        for (k, (i, j)) in mvn::tril_indices(d).into_iter().enumerate() {
            let mut e = dv[i] * z[j].abs() + v[i].abs() * dz[j] + 2.0 * U32 * (v[i] * z[j]).abs();
            if i == j {
                let sig = 1.0 / (1.0 + (-raw_n[k]).exp());
                let g = (v[i] * z[i] - 1.0 / l[(i, i)]).abs();
                e = (e + 2.0 * U32 / l[(i, i)]) * sig + U32 * g * sig;
            }
            e_raw[n * m + k] = e / b as f64;
        }
        for i in 0..d {
            e_mu[n * d + i] = dv[i] / b as f64;
        }
    }
    [e_raw, e_mu]
}

/// Raw outputs with diagonal `softplus⁻¹(10^U(lo, hi))` and off-diagonals per family, a batch
/// of 3, and data `x = μ + L z`, `z ∈ [−2, 2]ᵈ`. Everything f32-representable.
fn grad_case(
    lo: f64,
    hi: f64,
    off: OffDiag,
) -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (1usize..=7).prop_flat_map(move |d| {
        let m = tril_len(d);
        (
            Just(d),
            prop::collection::vec(lo..=hi, 3 * d),
            prop::collection::vec(-1.0f64..=1.0, 3 * m),
            prop::collection::vec(-1.0f64..=1.0, 3 * d),
            prop::collection::vec(-2.0f64..=2.0, 3 * d),
        )
            .prop_map(move |(_, logd, c, mu, z)| {
                let mut raw = vec![0.0; 3 * m];
                let mut x = vec![0.0; 3 * d];
                let mu: Vec<f64> = mu.into_iter().map(r32).collect();
                for n in 0..3 {
                    let diag = |i: usize| 10f64.powf(logd[n * d + i]);
                    for (k, (i, j)) in mvn::tril_indices(d).into_iter().enumerate() {
                        raw[n * m + k] = r32(if i == j {
                            reference::raw_diagonal_for(diag(i))
                        } else {
                            c[n * m + k]
                                * match off {
                                    OffDiag::Raw => 1.0,
                                    OffDiag::RowScaled => diag(i),
                                    OffDiag::Geometric => (diag(i) * diag(j)).sqrt(),
                                }
                        });
                    }
                    let l = reference::scale_tril(&raw[n * m..][..m]);
                    let xn = reference::sample_with_noise(&mu[n * d..][..d], &l, &z[n * d..][..d]);
                    for i in 0..d {
                        x[n * d + i] = r32(xn[i]);
                    }
                }
                (d, raw, mu, x)
            })
    })
}

/// burn autodiff gradient of `nll(x; μ, scale_tril(raw))` w.r.t. `raw` and `μ`.
fn burn_gradient(d: usize, raw: &[f64], mu: &[f64], x: &[f64]) -> [Vec<f64>; 2] {
    let ad = dev().autodiff();
    let (m, b) = (tril_len(d), x.len() / d);
    let raw_t = t2(raw, [b, m], &ad).require_grad();
    let mu_t = t2(mu, [b, d], &ad).require_grad();
    let loss = mvn::nll(t2(x, [b, d], &ad), mu_t.clone(), mvn::scale_tril(raw_t.clone()));
    let grads = loss.backward();
    [host(raw_t.grad(&grads).unwrap()), host(mu_t.grad(&grads).unwrap())]
}

/// Autodiff vs finite differences within `4 × gradient_bound + 2 × FD error`, and, where
/// `rtol` is given, also within `rtol · ‖g‖∞` (a fixed bar for benign factors).
fn check_gradient(
    d: usize,
    raw: &[f64],
    mu: &[f64],
    x: &[f64],
    rtol: Option<f64>,
) -> Result<(), TestCaseError> {
    let got = burn_gradient(d, raw, mu, x);
    let fd = fd_gradient(raw, mu, x, d);
    let bound = gradient_bound(raw, mu, x, d);
    for (w, name) in [(0, "∂/∂raw"), (1, "∂/∂μ")] {
        let scale = fd[w].iter().fold(0.0f64, |a, (g, _)| a.max(g.abs()));
        for (k, (g, &(f, fd_err))) in got[w].iter().zip(&fd[w]).enumerate() {
            let tol = 4.0 * bound[w][k] + 2.0 * fd_err + 1e-12;
            prop_assert!((g - f).abs() <= tol, "{name}[{k}]: autodiff {g} vs FD {f}: tol {tol:e}");
            if let Some(rtol) = rtol {
                prop_assert!(
                    (g - f).abs() <= rtol * scale,
                    "{name}[{k}]: autodiff {g} vs FD {f} (‖g‖∞ {scale:e})"
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(128))]

    /// burn's NLL gradient (f32 autodiff through softplus, the gather, the forward
    /// substitution and the log-determinant) w.r.t. raw outputs and means matches f64 central
    /// finite differences of the reference, within the derived bound of [`gradient_bound`], on
    /// factors with diagonal 1e-3..1e2 and all three off-diagonal families (batch of 3, d = 1..7).
    #[test]
    fn nll_gradient_matches_finite_differences(
        (d, raw, mu, x) in (0..3usize).prop_flat_map(|f| grad_case(-3.0, 2.0, FAMILIES[f]))
    ) {
        check_gradient(d, &raw, &mu, &x, None)?;
    }

    /// On benign factors (diagonal 0.1..10, row-scaled off-diagonals) the error is also below a
    /// fixed `1e-4 ‖g‖∞`.
    #[test]
    fn nll_gradient_relative_error_on_benign_factors((d, raw, mu, x) in grad_case(-1.0, 1.0, OffDiag::RowScaled)) {
        check_gradient(d, &raw, &mu, &x, Some(1e-4))?;
    }
}

/// Fixed test factors for the statistical tests (row-major 7×7).
fn test_factors() -> Vec<(&'static str, Vec<f64>)> {
    let d = 7;
    let mut rng = StdRng::seed_from_u64(2024);
    let mut gauss = || -> f64 { StandardNormal.sample(&mut rng) };
    // A generic factor: diagonal softplus(N(0,1)) + 1e-5, off-diagonals N(0, 0.5²).
    let raw: Vec<f64> = (0..tril_len(d)).map(|_| r32(gauss() * 0.7)).collect();
    let generic = reference::scale_tril(&raw).into_iter().map(r32).collect();
    // Ill-conditioned: diagonal 1e-3 … 1e2 log-spaced, off-diagonals 0.9·Lᵢᵢ·(±1).
    let mut ill = vec![0.0; d * d];
    for i in 0..d {
        let li = 10f64.powf(-3.0 + 5.0 * i as f64 / 6.0);
        for j in 0..i {
            ill[i * d + j] = r32(0.9 * li * if (i + j) % 2 == 0 { 1.0 } else { -1.0 });
        }
        ill[i * d + i] = r32(li);
    }
    // Strongly correlated: every row close to the first column (correlations ≈ 0.99).
    let mut corr = vec![0.0; d * d];
    for i in 0..d {
        corr[i * d] = 1.0;
        if i > 0 {
            corr[i * d + i] = r32(0.1 + 0.02 * i as f64);
        }
    }
    vec![("generic", generic), ("ill-conditioned", ill), ("correlated", corr)]
}

/// Largest |S_ij − C_ij| / sd(S_ij) over i ≤ j, where S is the known-mean sample covariance of
/// `n` draws and sd is that of a Gaussian with covariance `truth`:
/// `Var(S_ij) = (Σᵢᵢ Σⱼⱼ + Σᵢⱼ²) / n` (Wishart; `x_i x_j` has that variance for known mean).
fn max_z_score(s: &[f64], candidate: &[f64], truth: &[f64], d: usize, n: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..d {
        for j in 0..=i {
            let var = (truth[i * d + i] * truth[j * d + j] + truth[i * d + j].powi(2)) / n as f64;
            worst = worst.max((s[i * d + j] - candidate[i * d + j]).abs() / var.sqrt());
        }
    }
    worst
}

fn sample_covariance(x: &[f64], mu: &[f64], d: usize) -> Vec<f64> {
    let n = x.len() / d;
    let mut s = vec![0.0; d * d];
    for row in x.chunks(d) {
        for i in 0..d {
            for j in 0..d {
                s[i * d + j] += (row[i] - mu[i]) * (row[j] - mu[j]);
            }
        }
    }
    s.iter_mut().for_each(|v| *v /= n as f64);
    s
}

const N_DRAWS: usize = 200_000;

/// Checks the draws of `N(μ, L Lᵀ)` (`[n, d]`, host) and the test's power.
///
/// Acceptance: every one of the 28 distinct entries within 6 sd of `Σ = L Lᵀ`. For a correct
/// sampler each entry exceeds 6 sd with probability ≈ 2e-9 (S_ij is a mean of 2e5 i.i.d. terms,
/// so its CLT is accurate), 28 entries ≈ 6e-8 — and the seeds are fixed anyway. The bound is
/// tight, 6/√n ≈ 1.3% of `√(Σᵢᵢ Σⱼⱼ)`, so it cannot pass by luck: the same statistic must
/// *reject* the transposed convention `Lᵀ L` and the diagonal-only `diag(L Lᵀ)` by a wide margin.
fn check_draws(name: &str, x: &[f64], mu: &[f64], l: &[f64], d: usize) {
    let sigma = reference::covariance(l, d);
    let s = sample_covariance(x, mu, d);
    let n = x.len() / d;
    let z = max_z_score(&s, &sigma, &sigma, d, n);
    assert!(z <= 6.0, "{name}: sample covariance {z:.2} sd from L Lᵀ");
    let wrong = mat(l, d).transpose() * mat(l, d); // Lᵀ L (symmetric: storage order is moot)
    let wrong: Vec<f64> = wrong.iter().copied().collect();
    let mut diag_only = sigma.clone();
    for i in 0..d {
        for j in 0..d {
            if i != j {
                diag_only[i * d + j] = 0.0;
            }
        }
    }
    let z_wrong = max_z_score(&s, &wrong, &sigma, d, n);
    let z_diag = max_z_score(&s, &diag_only, &sigma, d, n);
    assert!(
        z_wrong > 60.0 && z_diag > 60.0,
        "{name}: the test has no power ({z_wrong:.1}, {z_diag:.1})"
    );
}

/// `sample_with_noise(μ, L, z) = μ + L z` with host-seeded `z ~ N(0, I)`: the sample covariance of
/// 2e5 draws matches `L Lᵀ` within 6 sd per entry, for generic, ill-conditioned (diagonal
/// 1e-3…1e2) and strongly correlated factors (see [`check_draws`]).
#[test]
fn sample_covariance_converges_to_l_lt() {
    let (d, device) = (7, dev());
    for (seed, (name, l)) in test_factors().into_iter().enumerate() {
        let mut rng = StdRng::seed_from_u64(100 + seed as u64);
        let z: Vec<f32> = (0..N_DRAWS * d).map(|_| StandardNormal.sample(&mut rng)).collect();
        let mu: Vec<f64> = (0..d).map(|i| r32(0.3 - 0.1 * i as f64)).collect();
        let mu_t = t2(&mu, [1, d], &device).expand([N_DRAWS, d]);
        let l_t = t3(&l, [1, d, d], &device).expand([N_DRAWS, d, d]);
        let z_t = Tensor::<2>::from_data(TensorData::new(z, [N_DRAWS, d]), &device);
        let x = host(mvn::sample_with_noise(mu_t, l_t, z_t));
        check_draws(name, &x, &mu, &l, d);
    }
}

/// The same through `MultivariateNormal::sample`, whose noise comes from the seeded device RNG.
#[test]
fn device_rng_sample_covariance_converges_to_l_lt() {
    let (d, device) = (7, dev());
    device.seed(77);
    let (name, l) = test_factors().swap_remove(0);
    let mu = vec![0.0; d];
    let dist = mvn::MultivariateNormal::new(
        Tensor::zeros([N_DRAWS, d], &device),
        t3(&l, [1, d, d], &device).expand([N_DRAWS, d, d]),
    );
    let x = host(dist.sample());
    check_draws(name, &x, &mu, &l, d);
    // The noise really is standard normal (not, e.g., uniform): its 4th moment is 3.
    let z = host(Tensor::<2>::random([N_DRAWS, 1], Distribution::Normal(0.0, 1.0), &device));
    let k = z.iter().map(|v| v.powi(4)).sum::<f64>() / N_DRAWS as f64;
    assert!((k - 3.0).abs() < 6.0 * (96.0f64 / N_DRAWS as f64).sqrt(), "kurtosis {k}");
}

/// A fixed data set and its maximum-likelihood Gaussian: `μ̂ = mean`, `Σ̂ = (1/n) Σ (x−μ̂)(x−μ̂)ᵀ`,
/// `L̂ = chol(Σ̂)` (nalgebra), and the raw outputs that produce `L̂`.
fn mle_fixture(d: usize, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = StdRng::seed_from_u64(9 + d as u64);
    let (_, l0) = test_factors().swap_remove(0);
    let mut x = Vec::with_capacity(n * d);
    for _ in 0..n {
        let z: Vec<f64> = (0..7).map(|_| StandardNormal.sample(&mut rng)).collect();
        let full = reference::sample_with_noise(&[0.2; 7], &l0, &z);
        x.extend(full[..d].iter().map(|v| r32(*v)));
    }
    let mean: Vec<f64> =
        (0..d).map(|i| x.iter().skip(i).step_by(d).sum::<f64>() / n as f64).collect();
    let s = sample_covariance(&x, &mean, d);
    let chol = nalgebra::Cholesky::new(mat(&s, d)).expect("sample covariance is SPD").l();
    let l_hat: Vec<f64> = chol.transpose().iter().copied().collect(); // row-major
    let raw = reference::raw_from_scale_tril(&l_hat, d);
    (x, mean, raw)
}

/// burn NLL and its gradient w.r.t. one shared `raw` ([m]) and `μ` ([d]) over the whole data set.
fn shared_param_nll(x: &[f64], mu: &[f64], raw: &[f64], d: usize) -> (f64, Vec<f64>, Vec<f64>) {
    let ad = dev().autodiff();
    let (m, n) = (tril_len(d), x.len() / d);
    let raw_t =
        Tensor::<1>::from_data(TensorData::new(raw.iter().map(|v| *v as f32).collect(), [m]), &ad)
            .require_grad();
    let mu_t =
        Tensor::<1>::from_data(TensorData::new(mu.iter().map(|v| *v as f32).collect(), [d]), &ad)
            .require_grad();
    let l = mvn::scale_tril(raw_t.clone().unsqueeze::<2>().expand([n, m]));
    let loss = mvn::nll(t2(x, [n, d], &ad), mu_t.clone().unsqueeze::<2>().expand([n, d]), l);
    let value = host(loss.clone())[0];
    let grads = loss.backward();
    (value, host(raw_t.grad(&grads).unwrap()), host(mu_t.grad(&grads).unwrap()))
}

fn ref_shared_nll(x: &[f64], mu: &[f64], raw: &[f64], d: usize) -> f64 {
    let n = x.len() / d;
    let l = reference::scale_tril(raw);
    let l_all: Vec<f64> = (0..n).flat_map(|_| l.clone()).collect();
    let mu_all: Vec<f64> = (0..n).flat_map(|_| mu.to_vec()).collect();
    reference::nll(x, &mu_all, &l_all, d)
}

/// The NLL of a fixed data set (n = 500, d = 3 and 7) is minimised exactly at its sample mean and
/// (biased, 1/n) sample covariance:
/// * its value there is `½ log det(2π Σ̂) + d/2` (to 1e-5 relative);
/// * burn's gradient w.r.t. the shared raw outputs and mean is ≈ 0: below 1e-3 of the gradient
///   norm at a point 0.1 away (an f32 sum over 500 rows of O(1) terms leaves ~1e-5);
/// * the f64 reference gradient (central differences) is below 1e-6;
/// * 200 random perturbations of size 1e-2 (f64 reference) and 50 of size 0.1 (burn) all
///   increase the NLL.
#[test]
fn nll_is_minimised_at_the_sample_covariance() {
    for d in [3, 7] {
        let (x, mean, raw) = mle_fixture(d, 500);
        let (m, n) = (tril_len(d), x.len() / d);
        let raw32: Vec<f64> = raw.iter().copied().map(r32).collect();
        let mean32: Vec<f64> = mean.iter().copied().map(r32).collect();
        let (value, g_raw, g_mu) = shared_param_nll(&x, &mean32, &raw32, d);

        let l_hat = reference::scale_tril(&raw);
        let log_det_sigma: f64 = (0..d).map(|i| 2.0 * l_hat[i * d + i].ln()).sum();
        let want =
            0.5 * (log_det_sigma + d as f64 * (2.0 * std::f64::consts::PI).ln()) + 0.5 * d as f64;
        assert!((value - want).abs() <= 1e-5 * want.abs().max(1.0), "d={d}: NLL {value} vs {want}");

        let norm = |v: &[f64]| v.iter().fold(0.0f64, |a, g| a.max(g.abs()));
        let off: Vec<f64> = raw32
            .iter()
            .enumerate()
            .map(|(k, v)| v + if k % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let (_, g_off_raw, g_off_mu) = shared_param_nll(&x, &mean32, &off, d);
        let reference_scale = norm(&g_off_raw).max(norm(&g_off_mu));
        assert!(reference_scale > 0.05, "d={d}: gradient 0.1 away is only {reference_scale}");
        let at_opt = norm(&g_raw).max(norm(&g_mu));
        assert!(
            at_opt <= 1e-3 * reference_scale,
            "d={d}: |∇NLL| at the MLE = {at_opt:e} (vs {reference_scale:e})"
        );

        let (f_raw, f_mu) = {
            let f = |r: &[f64], mu: &[f64]| ref_shared_nll(&x, mu, r, d);
            let h = 1e-6;
            let gr: Vec<f64> = (0..m)
                .map(|k| {
                    let (mut p, mut q) = (raw.clone(), raw.clone());
                    p[k] += h;
                    q[k] -= h;
                    (f(&p, &mean) - f(&q, &mean)) / (2.0 * h)
                })
                .collect();
            let gm: Vec<f64> = (0..d)
                .map(|k| {
                    let (mut p, mut q) = (mean.clone(), mean.clone());
                    p[k] += h;
                    q[k] -= h;
                    (f(&raw, &p) - f(&raw, &q)) / (2.0 * h)
                })
                .collect();
            (gr, gm)
        };
        assert!(
            norm(&f_raw).max(norm(&f_mu)) < 1e-6,
            "d={d}: reference gradient at the MLE {f_raw:?} {f_mu:?}"
        );

        let best = ref_shared_nll(&x, &mean, &raw, d);
        let mut rng = StdRng::seed_from_u64(5);
        for trial in 0..250 {
            let size = if trial < 200 { 1e-2 } else { 0.1 };
            let mut dir: Vec<f64> = (0..m + d).map(|_| StandardNormal.sample(&mut rng)).collect();
            let len = dir.iter().map(|v| v * v).sum::<f64>().sqrt();
            dir.iter_mut().for_each(|v| *v *= size / len);
            let r2: Vec<f64> = raw.iter().zip(&dir).map(|(a, b)| a + b).collect();
            let m2: Vec<f64> = mean.iter().zip(&dir[m..]).map(|(a, b)| a + b).collect();
            if trial < 200 {
                let v = ref_shared_nll(&x, &m2, &r2, d);
                assert!(v > best, "d={d}: perturbation {trial} lowered the NLL: {v} < {best}");
            } else {
                let r2: Vec<f64> = r2.into_iter().map(r32).collect();
                let m2: Vec<f64> = m2.into_iter().map(r32).collect();
                let (v, _, _) = shared_param_nll(&x, &m2, &r2, d);
                assert!(
                    v > value,
                    "d={d}: burn perturbation {trial} lowered the NLL: {v} < {value}"
                );
            }
        }
        let _ = n;
    }
}

/// d = 7: a batch of states → 28 raw outputs → `[b, 7, 7]` factors → `[b]` log-densities.
#[test]
fn shapes_d7_batched() {
    let device = dev();
    let raw = Tensor::<2>::random([13, 28], Distribution::Normal(0.0, 1.0), &device);
    let l = mvn::scale_tril(raw);
    assert_eq!(l.dims(), [13, 7, 7]);
    let x = Tensor::<2>::random([13, 7], Distribution::Normal(0.0, 1.0), &device);
    assert_eq!(mvn::log_prob(x.clone(), x.zeros_like(), l.clone()).dims(), [13]);
    assert_eq!(mvn::sample(x.zeros_like(), l.clone()).dims(), [13, 7]);
    assert_eq!(mvn::nll(x.clone(), x.zeros_like(), l).dims(), [1]);
}
