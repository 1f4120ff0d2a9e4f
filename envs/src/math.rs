//! The few rotation routines robosuite's controller and observations use, reproduced with their
//! numerical quirks. Quaternions are robosuite's `xyzw` unless a name says `wxyz` (MuJoCo's order).
//! Matrices are row-major `[f64; 9]`.

pub type Vec3 = [f64; 3];
pub type Mat3 = [f64; 9];
/// `[x, y, z, w]`.
pub type Quat = [f64; 4];

pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// `a · b` for row-major 3×3 matrices.
pub fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            c[3 * i + j] = (0..3).map(|k| a[3 * i + k] * b[3 * k + j]).sum();
        }
    }
    c
}

pub fn transpose(a: &Mat3) -> Mat3 {
    [a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]]
}

pub fn matvec(a: &Mat3, v: Vec3) -> Vec3 {
    [
        a[0] * v[0] + a[1] * v[1] + a[2] * v[2],
        a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
        a[6] * v[0] + a[7] * v[1] + a[8] * v[2],
    ]
}

/// MuJoCo `wxyz` to robosuite `xyzw`.
pub fn wxyz_to_xyzw(q: [f64; 4]) -> Quat {
    [q[1], q[2], q[3], q[0]]
}

/// Scaled axis-angle to quaternion (`transform_utils.axisangle2quat`); an angle that
/// `math.isclose`s zero (i.e. is exactly zero) gives the identity.
pub fn axisangle2quat(v: Vec3) -> Quat {
    let angle = norm(v);
    if angle == 0.0 {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let s = (angle / 2.0).sin();
    [v[0] / angle * s, v[1] / angle * s, v[2] / angle * s, (angle / 2.0).cos()]
}

/// Quaternion to rotation matrix exactly as robosuite's numba `quat2mat` computes it: the
/// quaternion is cast to float32 and the products are float32 (transform_utils.py:461-484), so
/// the result is only float32-accurate. Reproduced on purpose: it sets the OSC goal orientation.
pub fn quat2mat_f32(q: Quat) -> Mat3 {
    // Reordered to wxyz as robosuite does (`inds = [3, 0, 1, 2]`).
    let mut v = [q[3] as f32, q[0] as f32, q[1] as f32, q[2] as f32];
    let n: f32 = v.iter().map(|x| x * x).sum();
    if (n as f64) < f64::EPSILON * 4.0 {
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    }
    let s = (2.0 / n as f64).sqrt() as f32;
    for x in &mut v {
        *x *= s;
    }
    let q2 = |i: usize, j: usize| v[i] * v[j];
    let diag =
        |a: (usize, usize), b: (usize, usize)| 1.0 - q2(a.0, a.1) as f64 - q2(b.0, b.1) as f64;
    [
        diag((2, 2), (3, 3)),
        (q2(1, 2) - q2(3, 0)) as f64,
        (q2(1, 3) + q2(2, 0)) as f64,
        (q2(1, 2) + q2(3, 0)) as f64,
        diag((1, 1), (3, 3)),
        (q2(2, 3) - q2(1, 0)) as f64,
        (q2(1, 3) - q2(2, 0)) as f64,
        (q2(2, 3) + q2(1, 0)) as f64,
        diag((1, 1), (2, 2)),
    ]
}

/// Quaternion to rotation matrix in double precision.
pub fn quat2mat(q: Quat) -> Mat3 {
    let [x, y, z, w] = q;
    let n = x * x + y * y + z * z + w * w;
    if n < f64::EPSILON {
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    }
    let s = 2.0 / n;
    [
        1.0 - s * (y * y + z * z),
        s * (x * y - z * w),
        s * (x * z + y * w),
        s * (x * y + z * w),
        1.0 - s * (x * x + z * z),
        s * (y * z - x * w),
        s * (x * z - y * w),
        s * (y * z + x * w),
        1.0 - s * (x * x + y * y),
    ]
}

/// OSC orientation error between rotation matrices (control_utils.orientation_error):
/// ½ Σᵢ (current column i × desired column i).
pub fn orientation_error(desired: &Mat3, current: &Mat3) -> Vec3 {
    let col = |m: &Mat3, j: usize| [m[j], m[3 + j], m[6 + j]];
    let mut e = [0.0; 3];
    for j in 0..3 {
        let c = cross(col(current, j), col(desired, j));
        for k in 0..3 {
            e[k] += c[k];
        }
    }
    [0.5 * e[0], 0.5 * e[1], 0.5 * e[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_quat2mat_is_close_to_the_exact_one_but_not_equal() {
        let q = axisangle2quat([0.1, -0.2, 0.3]);
        let (a, b) = (quat2mat_f32(q), quat2mat(q));
        let err = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(err < 1e-6 && err > 0.0, "{err}");
    }

    #[test]
    fn axisangle_identity_and_rotation() {
        assert_eq!(axisangle2quat([0.0; 3]), [0.0, 0.0, 0.0, 1.0]);
        let r = quat2mat(axisangle2quat([0.0, 0.0, std::f64::consts::FRAC_PI_2]));
        let v = matvec(&r, [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-15 && (v[1] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn orientation_error_is_the_rotation_vector_for_small_angles() {
        let i = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let d = quat2mat(axisangle2quat([0.0, 0.0, 1e-3]));
        let e = orientation_error(&d, &i);
        assert!((e[2] - 1e-3).abs() < 1e-9 && e[0].abs() < 1e-12, "{e:?}");
    }
}
