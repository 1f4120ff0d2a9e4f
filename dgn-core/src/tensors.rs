//! Host ↔ tensor conversions used on the hot paths.

use burn::tensor::{Device, Tensor, TensorData};

/// A `[rows, cols]` tensor from row-major host data.
pub fn matrix(data: &[f32], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    assert_eq!(data.len(), rows * cols, "matrix data length");
    Tensor::from_data(TensorData::new(data.to_vec(), [rows, cols]), device)
}

/// A `[n]` tensor from host data.
pub fn vector(data: &[f32], device: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(data.to_vec(), [data.len()]), device)
}

/// The values of a float tensor, row-major.
pub fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().expect("float tensor")
}

/// The first element of a one-element tensor.
pub fn scalar(t: Tensor<1>) -> f64 {
    host(t)[0] as f64
}
