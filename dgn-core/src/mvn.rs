//! The multivariate normal DGN samples its exploration noise from, parameterised (paper §3.2) by
//! the lower-triangular Cholesky factor `L` of its covariance, `Σ = L Lᵀ`, built from raw network
//! outputs exactly as the official code does (`learned_cov.py:102-143`):
//!
//! * the `d(d+1)/2` raw outputs fill the lower triangle in `torch.tril_indices(d, d)` order, i.e.
//!   row-major `(0,0), (1,0), (1,1), (2,0), (2,1), (2,2), …` ([`tril_indices`]);
//! * the diagonal is `softplus(raw) + 1e-5` ([`COV_DIAGONAL_EPS`]), the off-diagonals stay raw.
//!
//! Everything below works on burn tensors batched over a leading dimension and is differentiable
//! (the DGN fit minimises [`nll`] by gradient descent). burn has no Cholesky or triangular solve,
//! so [`solve_lower_triangular`] is a hand-written forward substitution; `Σ` is never formed nor
//! inverted. [`reference`] holds plain `f64` versions of each function for tests and tools.
//!
//! Shapes: `b` = batch, `d` = event dimension (7 for robosuite OSC actions), `m = d(d+1)/2`.

use burn::tensor::activation::softplus;
use burn::tensor::{Bool, Device, Distribution, Int, Tensor, TensorData};

/// Added to the softplus of each raw diagonal output (`cov_diagonal_eps`, `learned_cov.py:30`),
/// so that `Lᵢᵢ ≥ 1e-5 > 0` however negative the raw output is.
pub const COV_DIAGONAL_EPS: f64 = 1e-5;

/// `½ ln 2π`.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Number of free entries of a `d×d` lower-triangular matrix: `m = d(d+1)/2` (28 for `d = 7`).
pub const fn tril_len(d: usize) -> usize {
    d * (d + 1) / 2
}

/// Inverse of [`tril_len`]: the `d` with `d(d+1)/2 = m`, if there is one.
pub fn tril_dim(m: usize) -> Option<usize> {
    (0..=m).find(|&d| tril_len(d) >= m).filter(|&d| tril_len(d) == m)
}

/// `(row, col)` of the k-th raw output, `torch.tril_indices(d, d)` order (row-major):
/// `(0,0), (1,0), (1,1), (2,0), (2,1), (2,2), …`. Entry `(i, j)`, `j ≤ i`, is raw output
/// `k = i(i+1)/2 + j`.
pub fn tril_indices(d: usize) -> Vec<(usize, usize)> {
    (0..d).flat_map(|i| (0..=i).map(move |j| (i, j))).collect()
}

/// Fills the Cholesky factor from raw outputs:
///
/// `Lᵢⱼ = raw_{i(i+1)/2+j}` for `j < i`, `Lᵢᵢ = softplus(raw_{i(i+1)/2+i}) + 1e-5`, `Lᵢⱼ = 0` for
/// `j > i` (paper §3.2: "softplus is applied to the diagonal of this matrix to ensure that it is
/// positive").
///
/// # Shapes
/// - `raw`: `[b, m]` with `m = d(d+1)/2`
/// - output: `[b, d, d]`
///
/// # Panics
/// If `m` is not a triangular number.
pub fn scale_tril(raw: Tensor<2>) -> Tensor<3> {
    let [b, m] = raw.dims();
    let d = tril_dim(m).unwrap_or_else(|| panic!("{m} raw outputs is not d(d+1)/2 for any d"));
    let device = raw.device();
    // Gather from [raw | 0]: column m is the zero the upper triangle reads.
    let index: Vec<i64> = (0..d * d)
        .map(|ij| {
            let (i, j) = (ij / d, ij % d);
            if j <= i {
                (i * (i + 1) / 2 + j) as i64
            } else {
                m as i64
            }
        })
        .collect();
    let index = Tensor::<1, Int>::from_data(TensorData::new(index, [d * d]), &device);
    let padded = Tensor::cat(vec![raw.clone(), Tensor::zeros([b, 1], &device)], 1);
    let full = padded.select(1, index).reshape([b, d, d]);
    let diag = softplus(full.clone(), 1.0).add_scalar(COV_DIAGONAL_EPS);
    full.mask_where(diagonal_mask(b, d, &device), diag)
}

/// `[b, d, d]` mask, true on the diagonal.
fn diagonal_mask(b: usize, d: usize, device: &Device) -> Tensor<3, Bool> {
    Tensor::<2>::eye(d, device).equal_elem(1.0).unsqueeze::<3>().expand([b, d, d])
}

/// The diagonals `Lᵢᵢ` of a batch of matrices: `[b, d, d]` → `[b, d]` (a gather: no other entry
/// is read, so a non-finite upper triangle cannot leak in).
pub fn diagonal(l: Tensor<3>) -> Tensor<2> {
    let [b, d, _] = l.dims();
    let index: Vec<i64> = (0..d).map(|i| (i * (d + 1)) as i64).collect();
    let index = Tensor::<1, Int>::from_data(TensorData::new(index, [d]), &l.device());
    l.reshape([b, d * d]).select(1, index)
}

/// Solves `L z = r` for lower-triangular `L` by forward substitution:
///
/// `zᵢ = (rᵢ − Σ_{j<i} Lᵢⱼ zⱼ) / Lᵢᵢ`, `i = 0, …, d−1`.
///
/// Only the lower triangle of `L` is read. This is backward stable: the computed `ẑ` solves
/// `(L + δL) ẑ = r` with `|δL| ≤ γ_d |L|` componentwise, `γ_d ≈ d·u` (Higham, *Accuracy and
/// Stability of Numerical Algorithms*, Thm 8.5), whatever the conditioning of `L`.
///
/// # Shapes
/// - `l`: `[b, d, d]`, `r`: `[b, d]`
/// - output: `[b, d]`
pub fn solve_lower_triangular(l: Tensor<3>, r: Tensor<2>) -> Tensor<2> {
    let [b, d, d2] = l.dims();
    assert_eq!(d, d2, "L must be square, got [{b}, {d}, {d2}]");
    assert_eq!(r.dims(), [b, d], "r must be [b, d] = [{b}, {d}]");
    let diag = diagonal(l.clone());
    let mut z: Option<Tensor<2>> = None; // z_0..z_{i-1}, [b, i]
    for i in 0..d {
        let mut zi = r.clone().slice([0..b, i..i + 1]);
        if let Some(prev) = &z {
            let row = l.clone().slice([0..b, i..i + 1, 0..i]).reshape([b, i]);
            zi = zi - (row * prev.clone()).sum_dim(1);
        }
        zi = zi / diag.clone().slice([0..b, i..i + 1]);
        z = Some(match z {
            None => zi,
            Some(prev) => Tensor::cat(vec![prev, zi], 1),
        });
    }
    z.expect("d ≥ 1")
}

/// Log-density of `N(μ, L Lᵀ)` at `x`:
///
/// `log p(x; μ, L) = −½ ‖L⁻¹(x − μ)‖² − Σᵢ log Lᵢᵢ − (d/2) log 2π`,
///
/// which is `−½ (x−μ)ᵀ Σ⁻¹ (x−μ) − ½ log det Σ − (d/2) log 2π` with `Σ = L Lᵀ` (so
/// `log det Σ = 2 Σᵢ log Lᵢᵢ`); `L⁻¹(x − μ)` comes from [`solve_lower_triangular`].
///
/// # Shapes
/// - `x`, `loc`: `[b, d]`; `l`: `[b, d, d]` with a positive diagonal
/// - output: `[b]`
pub fn log_prob(x: Tensor<2>, loc: Tensor<2>, l: Tensor<3>) -> Tensor<1> {
    let [b, d] = x.dims();
    let z = solve_lower_triangular(l.clone(), x - loc);
    let half_quad = z.square().sum_dim(1).mul_scalar(0.5);
    let log_det_l = diagonal(l).log().sum_dim(1);
    (-half_quad - log_det_l).sub_scalar(d as f64 * HALF_LN_2PI).reshape([b])
}

/// Negative log-likelihood of a batch, the DGN loss (paper eq. 2, averaged over the minibatch as
/// in `learned_cov.py:273-278`):
///
/// `NLL = −(1/b) Σₙ log p(xₙ; μₙ, Lₙ)`.
///
/// # Shapes
/// - `x`, `loc`: `[b, d]`; `l`: `[b, d, d]`
/// - output: `[1]`
pub fn nll(x: Tensor<2>, loc: Tensor<2>, l: Tensor<3>) -> Tensor<1> {
    -log_prob(x, loc, l).mean()
}

/// Reparameterised sample from given standard-normal noise:
///
/// `x = μ + L z`, `z ~ N(0, I)`, so that `Cov x = L Lᵀ`.
///
/// Unlike [`solve_lower_triangular`] this is a full batched matmul: the upper triangle of `l`
/// must be zero, as [`scale_tril`] makes it.
///
/// # Shapes
/// - `loc`, `z`: `[b, d]`; `l`: `[b, d, d]`
/// - output: `[b, d]`
pub fn sample_with_noise(loc: Tensor<2>, l: Tensor<3>, z: Tensor<2>) -> Tensor<2> {
    let [b, d] = z.dims();
    loc + l.matmul(z.reshape([b, d, 1])).reshape([b, d])
}

/// `x = μ + L z` with `z ~ N(0, I)` drawn from the device's RNG ([`Device::seed`] seeds it).
///
/// # Shapes
/// - `loc`: `[b, d]`; `l`: `[b, d, d]`
/// - output: `[b, d]`
pub fn sample(loc: Tensor<2>, l: Tensor<3>) -> Tensor<2> {
    let z = Tensor::random(loc.dims(), Distribution::Normal(0.0, 1.0), &loc.device());
    sample_with_noise(loc, l, z)
}

/// A batch of multivariate normals `N(μₙ, Lₙ Lₙᵀ)`, like torch's
/// `MultivariateNormal(loc, scale_tril)`.
#[derive(Debug, Clone)]
pub struct MultivariateNormal {
    /// `μ`, `[b, d]`.
    pub loc: Tensor<2>,
    /// `L`, `[b, d, d]`, lower-triangular with a positive diagonal.
    pub scale_tril: Tensor<3>,
}

impl MultivariateNormal {
    /// From a mean and a factor. Panics on mismatched shapes.
    pub fn new(loc: Tensor<2>, scale_tril: Tensor<3>) -> Self {
        let [b, d] = loc.dims();
        assert_eq!(scale_tril.dims(), [b, d, d], "scale_tril must be [b, d, d] = [{b}, {d}, {d}]");
        Self { loc, scale_tril }
    }

    /// From raw network outputs `[b, d(d+1)/2]` via [`scale_tril`].
    pub fn from_raw(loc: Tensor<2>, raw: Tensor<2>) -> Self {
        Self::new(loc, scale_tril(raw))
    }

    /// Zero-mean (DGN's noise distribution, `N(0, Σ_φ(s))`) from raw outputs `[b, d(d+1)/2]`.
    pub fn zero_mean_from_raw(raw: Tensor<2>) -> Self {
        let l = scale_tril(raw);
        let [b, d, _] = l.dims();
        Self::new(Tensor::zeros([b, d], &l.device()), l)
    }

    /// `(batch, d)`.
    pub fn dims(&self) -> [usize; 2] {
        self.loc.dims()
    }

    /// [`log_prob`] of `x`, `[b, d]` → `[b]`.
    pub fn log_prob(&self, x: Tensor<2>) -> Tensor<1> {
        log_prob(x, self.loc.clone(), self.scale_tril.clone())
    }

    /// [`nll`] of `x`, `[b, d]` → `[1]`.
    pub fn nll(&self, x: Tensor<2>) -> Tensor<1> {
        nll(x, self.loc.clone(), self.scale_tril.clone())
    }

    /// [`sample`], `[b, d]`.
    pub fn sample(&self) -> Tensor<2> {
        sample(self.loc.clone(), self.scale_tril.clone())
    }

    /// [`sample_with_noise`], `[b, d]` → `[b, d]`.
    pub fn sample_with_noise(&self, z: Tensor<2>) -> Tensor<2> {
        sample_with_noise(self.loc.clone(), self.scale_tril.clone(), z)
    }

    /// `Σ = L Lᵀ`, `[b, d, d]`: for diagnostics only, the density never forms it.
    pub fn covariance(&self) -> Tensor<3> {
        self.scale_tril.clone().matmul(self.scale_tril.clone().swap_dims(1, 2))
    }
}

/// Plain `f64` versions of the functions above, one distribution at a time, for tests and tools.
/// Matrices are row-major `d×d` slices.
pub mod reference {
    use super::{tril_dim, COV_DIAGONAL_EPS, HALF_LN_2PI};

    /// `softplus(x) = ln(1 + eˣ)`, evaluated stably as `max(x, 0) + ln(1 + e^{−|x|})`. burn's
    /// returns `x` above 20, which differs by less than `e⁻²⁰ ≈ 2·10⁻⁹`.
    pub fn softplus(x: f64) -> f64 {
        x.max(0.0) + (-x.abs()).exp().ln_1p()
    }

    /// Inverse softplus, `ln(eʸ − 1)` for `y > 0`, stably `y + ln(1 − e^{−y})`.
    pub fn softplus_inv(y: f64) -> f64 {
        assert!(y > 0.0, "softplus⁻¹ needs y > 0, got {y}");
        y + (-(-y).exp()).ln_1p()
    }

    /// The raw output that gives diagonal entry `Lᵢᵢ = y`: `softplus⁻¹(y − 1e-5)`.
    pub fn raw_diagonal_for(y: f64) -> f64 {
        softplus_inv(y - COV_DIAGONAL_EPS)
    }

    /// `L` (row-major `d×d`) from `d(d+1)/2` raw outputs, as [`super::scale_tril`].
    pub fn scale_tril(raw: &[f64]) -> Vec<f64> {
        let d = tril_dim(raw.len()).expect("raw.len() must be d(d+1)/2");
        let mut l = vec![0.0; d * d];
        for (k, (i, j)) in super::tril_indices(d).into_iter().enumerate() {
            l[i * d + j] = if i == j { softplus(raw[k]) + COV_DIAGONAL_EPS } else { raw[k] };
        }
        l
    }

    /// Raw outputs that reproduce a given `L` (inverse of [`scale_tril`]; needs `Lᵢᵢ > 1e-5`).
    pub fn raw_from_scale_tril(l: &[f64], d: usize) -> Vec<f64> {
        super::tril_indices(d)
            .into_iter()
            .map(|(i, j)| if i == j { raw_diagonal_for(l[i * d + j]) } else { l[i * d + j] })
            .collect()
    }

    /// Forward substitution `zᵢ = (rᵢ − Σ_{j<i} Lᵢⱼ zⱼ) / Lᵢᵢ`.
    pub fn solve_lower_triangular(l: &[f64], r: &[f64]) -> Vec<f64> {
        let d = r.len();
        assert_eq!(l.len(), d * d);
        let mut z = vec![0.0; d];
        for i in 0..d {
            let s: f64 = (0..i).map(|j| l[i * d + j] * z[j]).sum();
            z[i] = (r[i] - s) / l[i * d + i];
        }
        z
    }

    /// `log p(x; μ, L) = −½ ‖L⁻¹(x − μ)‖² − Σᵢ log Lᵢᵢ − (d/2) log 2π`.
    pub fn log_prob(x: &[f64], loc: &[f64], l: &[f64]) -> f64 {
        let d = x.len();
        let r: Vec<f64> = x.iter().zip(loc).map(|(x, m)| x - m).collect();
        let z = solve_lower_triangular(l, &r);
        let log_det_l: f64 = (0..d).map(|i| l[i * d + i].ln()).sum();
        -0.5 * z.iter().map(|z| z * z).sum::<f64>() - log_det_l - d as f64 * HALF_LN_2PI
    }

    /// `NLL = −(1/n) Σₙ log p(xₙ; μₙ, Lₙ)` over `n` rows of `x`, `loc` (`n×d`) and `l` (`n×d×d`).
    pub fn nll(x: &[f64], loc: &[f64], l: &[f64], d: usize) -> f64 {
        let n = x.len() / d;
        let total: f64 = (0..n)
            .map(|k| log_prob(&x[k * d..][..d], &loc[k * d..][..d], &l[k * d * d..][..d * d]))
            .sum();
        -total / n as f64
    }

    /// `x = μ + L z`.
    pub fn sample_with_noise(loc: &[f64], l: &[f64], z: &[f64]) -> Vec<f64> {
        let d = loc.len();
        (0..d).map(|i| loc[i] + (0..=i).map(|j| l[i * d + j] * z[j]).sum::<f64>()).collect()
    }

    /// `Σ = L Lᵀ`.
    pub fn covariance(l: &[f64], d: usize) -> Vec<f64> {
        let mut s = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                s[i * d + j] = (0..d).map(|k| l[i * d + k] * l[j * d + k]).sum();
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dev() -> Device {
        Device::flex()
    }

    fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    #[test]
    fn tril_indices_are_torch_row_major() {
        assert_eq!(tril_indices(3), vec![(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2)]);
        assert_eq!(tril_len(7), 28);
        assert_eq!(tril_dim(28), Some(7));
        assert_eq!(tril_dim(1), Some(1));
        assert_eq!(tril_dim(0), Some(0));
        assert_eq!(tril_dim(27), None);
        for d in 0..12 {
            assert_eq!(tril_dim(tril_len(d)), Some(d));
            assert_eq!(tril_indices(d).len(), tril_len(d));
        }
    }

    /// Hand-computable fill: raw = [0, 2, ln(e−1), −3, 4, 20.5] → softplus(0) = ln 2,
    /// softplus(ln(e−1)) = 1, softplus(20.5) = 20.5 (burn's linear branch).
    #[test]
    fn scale_tril_fills_row_major_with_softplus_diagonal() {
        let a = (std::f64::consts::E - 1.0).ln() as f32;
        let raw = Tensor::<2>::from_data([[0.0, 2.0, a, -3.0, 4.0, 20.5]], &dev());
        let l = to_vec(scale_tril(raw));
        let eps = COV_DIAGONAL_EPS as f32;
        let want = [
            [std::f32::consts::LN_2 + eps, 0.0, 0.0],
            [2.0, 1.0 + eps, 0.0],
            [-3.0, 4.0, 20.5 + eps],
        ];
        for i in 0..3 {
            for j in 0..3 {
                let (got, w) = (l[i * 3 + j], want[i][j]);
                assert!(
                    (got - w).abs() <= 1e-6 * w.abs().max(1.0),
                    "L[{i}][{j}] = {got}, want {w}"
                );
            }
        }
        // Off-diagonals are copied bit for bit, the upper triangle is exactly 0.
        assert_eq!((l[3], l[6], l[7]), (2.0, -3.0, 4.0));
        assert_eq!((l[1], l[2], l[5]), (0.0, 0.0, 0.0));
    }

    #[test]
    fn scale_tril_agrees_with_the_reference() {
        let raw: Vec<f64> = (0..28).map(|k| ((k * 37 % 17) as f64 - 8.0) * 0.7).collect();
        let raw32: Vec<f32> = raw.iter().map(|&v| v as f32).collect();
        let t = Tensor::<2>::from_data(TensorData::new(raw32.clone(), [1, 28]), &dev());
        let got = to_vec(scale_tril(t));
        let want = reference::scale_tril(&raw32.iter().map(|&v| v as f64).collect::<Vec<_>>());
        for (g, w) in got.iter().zip(&want) {
            assert!((*g as f64 - w).abs() <= 2e-7 * w.abs().max(1.0), "{g} vs {w}");
        }
        let back = reference::raw_from_scale_tril(&want, 7);
        for (b, r) in back.iter().zip(&raw32) {
            assert!((b - *r as f64).abs() < 1e-9, "{b} vs {r}");
        }
    }

    /// `L = [[2, 0], [1, 4]]`, `x − μ = [2, 9]` → `z = [1, 2]`,
    /// `log p = −½·5 − ln 8 − ln 2π`.
    #[test]
    fn log_prob_by_hand() {
        let d = dev();
        let l = Tensor::<3>::from_data([[[2.0, 0.0], [1.0, 4.0]]], &d);
        let x = Tensor::<2>::from_data([[3.0, 8.0]], &d);
        let mu = Tensor::<2>::from_data([[1.0, -1.0]], &d);
        let z = to_vec(solve_lower_triangular(l.clone(), x.clone() - mu.clone()));
        assert_eq!(z, vec![1.0, 2.0]);
        let want = -2.5 - 8f64.ln() - (2.0 * std::f64::consts::PI).ln();
        let got = to_vec(log_prob(x.clone(), mu.clone(), l.clone()))[0] as f64;
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        let nll = to_vec(nll(x, mu, l))[0] as f64;
        assert!((nll + want).abs() < 1e-6);
    }

    /// The upper triangle is never read (a NaN there changes nothing), and `sample = μ + L z` by hand.
    #[test]
    fn solve_ignores_upper_triangle_and_sample_by_hand() {
        let d = dev();
        let l = Tensor::<3>::from_data([[[2.0, f32::NAN], [1.0, 4.0]]], &d);
        let r = Tensor::from_data([[2.0, 9.0]], &d);
        assert_eq!(to_vec(solve_lower_triangular(l.clone(), r.clone())), vec![1.0, 2.0]);
        assert!(to_vec(log_prob(r.clone(), r.zeros_like(), l))[0].is_finite());
        let l = Tensor::<3>::from_data([[[2.0, 0.0], [1.0, 4.0]], [[1.0, 0.0], [0.0, 1.0]]], &d);
        let mu = Tensor::<2>::from_data([[1.0, -1.0], [0.5, 0.5]], &d);
        let z = Tensor::<2>::from_data([[1.0, 2.0], [-1.0, 3.0]], &d);
        assert_eq!(to_vec(sample_with_noise(mu, l, z)), vec![3.0, 8.0, -0.5, 3.5]);
    }

    #[test]
    fn batched_shapes_for_d7() {
        let d = dev();
        let raw = Tensor::<2>::random([5, 28], Distribution::Normal(0.0, 1.0), &d);
        let dist = MultivariateNormal::zero_mean_from_raw(raw);
        assert_eq!(dist.dims(), [5, 7]);
        assert_eq!(dist.scale_tril.dims(), [5, 7, 7]);
        assert_eq!(dist.covariance().dims(), [5, 7, 7]);
        let x = dist.sample();
        assert_eq!(x.dims(), [5, 7]);
        assert_eq!(dist.log_prob(x.clone()).dims(), [5]);
        assert_eq!(dist.nll(x).dims(), [1]);
    }

    #[test]
    #[should_panic(expected = "not d(d+1)/2")]
    fn scale_tril_rejects_non_triangular_widths() {
        let _ = scale_tril(Tensor::<2>::zeros([2, 27], &dev()));
    }
}
