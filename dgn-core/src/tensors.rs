//! Host ↔ tensor conversions used on the hot paths.

use burn::tensor::{Device, Tensor, TensorData};

/// A `[rows, cols]` tensor from row-major host data.
pub fn matrix(data: &[f32], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    assert_eq!(data.len(), rows * cols, "matrix data length");
    Tensor::from_data(TensorData::new(data.to_vec(), [rows, cols]), device)
}

/// The values of a float tensor, row-major.
pub fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().expect("float tensor")
}

/// The first element of a one-element tensor.
pub fn scalar(t: Tensor<1>) -> f64 {
    host(t)[0] as f64
}

/// Rows `[a_i, b_i]` of two row-major matrices with `da` and `db` columns (a critic's `[s, a]`).
pub fn concat_rows(a: &[f32], da: usize, b: &[f32], db: usize) -> Vec<f32> {
    a.chunks_exact(da)
        .zip(b.chunks_exact(db))
        .flat_map(|(x, y)| x.iter().chain(y).copied())
        .collect()
}

/// The column minima of a row-major `[rows, n]` host matrix (an ensemble's `[K, n]` values):
/// `min_k x[k, i]` for each of the `n` columns.
pub fn min_rows(x: &[f32], n: usize) -> Vec<f32> {
    (0..n).map(|i| x.iter().skip(i).step_by(n).fold(f32::INFINITY, |a, &q| a.min(q))).collect()
}
