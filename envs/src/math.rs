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
        let (a, b) = (quat2mat_numba(q), quat2mat(q));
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

// ---------------------------------------------------------------------------------------------
// Object-pose observables (robosuite 1.4.1 `transform_utils` as its numba-jitted, float32 paths
// compute them): `pose2mat`, `pose_inv`, `pose_in_A_to_pose_in_B`, `mat2quat`.

/// robosuite's numba `quat2mat` bit for bit (transform_utils.py:461-487), as measured against the
/// jitted function: the quaternion is cast to float32; `n = q·q` is numpy/numba's float32 `dot`
/// (OpenBLAS `sdot`: float32 products summed in double, rounded to float32); the in-place
/// `q *= sqrt(2 / n)` multiplies in double and rounds to float32; the outer product is float32; the
/// diagonal `1.0 - a - b` is double, the off-diagonal sums float32.
///
/// (Scaling by a float32 `sqrt(2/n)` and summing `n` in float32 instead makes 60 % of 3000 random
/// matrices differ from robosuite's, by up to 7.2e-7, enough to move chaotic replays by 1e-2.)
/// It sets the OSC goal orientation.
pub fn quat2mat_numba(q: Quat) -> Mat3 {
    let mut v = [q[3] as f32, q[0] as f32, q[1] as f32, q[2] as f32];
    let n = v.iter().fold(0.0f64, |acc, x| acc + (x * x) as f64) as f32;
    if (n as f64) < f64::EPSILON * 4.0 {
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    }
    let s = (2.0 / n as f64).sqrt();
    for x in &mut v {
        *x = (*x as f64 * s) as f32;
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

/// Eigen-decomposition of a symmetric 4×4 matrix by cyclic Jacobi rotations, in double precision.
/// Returns the eigenvalues and the eigenvectors as the columns of `v` (row-major).
pub fn sym_eigen4(a: [[f64; 4]; 4]) -> ([f64; 4], [[f64; 4]; 4]) {
    let mut a = a;
    let mut v = [[0.0; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..4)
            .flat_map(|p| (p + 1..4).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        if off == 0.0 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if a[p][q] == 0.0 {
                    continue;
                }
                // Rotation that annihilates a[p][q] (Golub & Van Loan, Algorithm 8.4.1).
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (rp, rq) = (a[p], a[q]);
                a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
                a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2], a[3][3]], v)
}

/// robosuite's numba `mat2quat` (transform_utils.py:316-355): the matrix is cast to float32, the
/// symmetric matrix `K` is built and divided by 3 in float32, and the quaternion is the
/// eigenvector of `K`'s largest eigenvalue, sign-fixed to w ≥ 0, returned as a **float32** array
/// (values here are the float32 numbers as f64). robosuite gets the eigenvector from LAPACK's
/// float32 `ssyevd`; this takes the double-precision eigenvector of the same float32 `K` and
/// rounds it to float32, so the two differ by ssyevd's own rounding (measured over 20 000
/// random rotations: mean 1e-7, max 5e-7).
pub fn mat2quat_f32(m: &Mat3) -> Quat {
    let f = |i: usize, j: usize| m[3 * i + j] as f32;
    let (m00, m01, m02) = (f(0, 0), f(0, 1), f(0, 2));
    let (m10, m11, m12) = (f(1, 0), f(1, 1), f(1, 2));
    let (m20, m21, m22) = (f(2, 0), f(2, 1), f(2, 2));
    // Lower triangle, as robosuite fills it (eigh reads UPLO='L').
    let lower: [[f32; 4]; 4] = [
        [m00 - m11 - m22, 0.0, 0.0, 0.0],
        [m01 + m10, m11 - m00 - m22, 0.0, 0.0],
        [m02 + m20, m12 + m21, m22 - m00 - m11, 0.0],
        [m21 - m12, m02 - m20, m10 - m01, m00 + m11 + m22],
    ];
    let mut k = [[0.0f64; 4]; 4];
    for i in 0..4 {
        for j in 0..=i {
            let x = (lower[i][j] / 3.0) as f64;
            k[i][j] = x;
            k[j][i] = x;
        }
    }
    let (w, v) = sym_eigen4(k);
    let mut best = 0;
    for i in 1..4 {
        if w[i] > w[best] {
            best = i;
        }
    }
    // K's rows are (x, y, z, w) in robosuite's index order [3, 0, 1, 2] → w is row 3.
    let mut q = [v[0][best], v[1][best], v[2][best], v[3][best]];
    let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
    for x in &mut q {
        *x /= n;
    }
    if q[3] < 0.0 {
        for x in &mut q {
            *x = -*x;
        }
    }
    q.map(|x| x as f32 as f64)
}

/// `T.pose2mat((pos, quat))`: a float32 homogeneous matrix, so both the rotation (from
/// [`quat2mat_numba`]) and the translation are rounded to float32. Returned as (R, t) in f64.
pub fn pose2mat_f32(pos: Vec3, quat: Quat) -> (Mat3, Vec3) {
    let r = quat2mat_numba(quat).map(|x| x as f32 as f64);
    (r, pos.map(|x| x as f32 as f64))
}

/// `T.pose_inv`: (Rᵀ, −Rᵀ·t) in double precision.
pub fn pose_inv(pose: &(Mat3, Vec3)) -> (Mat3, Vec3) {
    let rt = transpose(&pose.0);
    let t = matvec(&rt, pose.1);
    (rt, [-t[0], -t[1], -t[2]])
}

/// `T.pose_in_A_to_pose_in_B(pose_A, pose_A_in_B)` = `pose_A_in_B · pose_A`, double precision.
pub fn pose_in_a_to_pose_in_b(pose_a: &(Mat3, Vec3), pose_a_in_b: &(Mat3, Vec3)) -> (Mat3, Vec3) {
    let (rb, tb) = pose_a_in_b;
    let (ra, ta) = pose_a;
    let r = matmul(rb, ra);
    let t = matvec(rb, *ta);
    (r, [t[0] + tb[0], t[1] + tb[1], t[2] + tb[2]])
}

/// The `<obj>_to_robot0_eef_pos` / `_quat` pair robosuite's object sensors build
/// (pick_place.py:648-660 and the same code in nut_assembly.py / tool_hang.py):
/// `world_pose_in_gripper = pose_inv(pose2mat(eef_pos, eef_quat))`,
/// `rel = pose_in_A_to_pose_in_B(pose2mat(obj_pos, obj_quat), world_pose_in_gripper)`,
/// `(rel_pos, rel_quat) = mat2pose(rel)`. `rel_pos` is double precision (computed from float32-rounded
/// inputs), `rel_quat` float32.
pub fn obj_to_eef_pose(
    obj_pos: Vec3,
    obj_quat: Quat,
    eef_pos: Vec3,
    eef_quat: Quat,
) -> (Vec3, Quat) {
    let world_in_gripper = pose_inv(&pose2mat_f32(eef_pos, eef_quat));
    let rel = pose_in_a_to_pose_in_b(&pose2mat_f32(obj_pos, obj_quat), &world_in_gripper);
    (rel.1, mat2quat_f32(&rel.0))
}

#[cfg(test)]
mod numba_tests {
    use super::*;

    // Reference values computed by robosuite 1.4.1's jitted transform_utils (numba, numpy 1.26).

    #[test]
    fn quat2mat_numba_is_bit_exact() {
        let cases: [([f64; 4], [f64; 9]); 3] = [
            (
                [0.017995102771955096, 0.7156132333662547, 0.6445509809996788, -0.2685663966315829],
                [
                    -0.855096697807312,
                    0.37196454405784607,
                    -0.3611818253993988,
                    -0.3204543888568878,
                    0.16846038575749844,
                    0.9321643114089966,
                    0.40757688879966736,
                    0.9128327369689941,
                    -0.0248523784102872,
                ],
            ),
            (
                [
                    -0.3575101813353079,
                    -0.6327668149154987,
                    0.6835698479710962,
                    -0.06726731099176335,
                ],
                [
                    -0.7353232502937317,
                    0.5444049835205078,
                    -0.4036372900009155,
                    0.36047738790512085,
                    -0.1901625096797943,
                    -0.9131781458854675,
                    -0.5738953948020935,
                    -0.816983163356781,
                    -0.05641487240791321,
                ],
            ),
            (
                [0.2944554520235995, -0.7282974084340731, 0.617603040587571, -0.0380178365872856],
                [
                    -0.8237012624740601,
                    -0.38194239139556885,
                    0.41908973455429077,
                    -0.4758620858192444,
                    0.06372489035129547,
                    -0.8772082328796387,
                    0.3083365559577942,
                    -0.92198646068573,
                    -0.23424218595027924,
                ],
            ),
        ];
        for (q, r) in cases {
            assert_eq!(quat2mat_numba(q), r, "{q:?}");
        }
    }

    #[test]
    fn mat2quat_f32_is_within_ssyevd_rounding() {
        let cases: [([f64; 9], [f64; 4]); 3] = [
            (
                [
                    0.613299884700002,
                    0.19683814215387474,
                    -0.7649300603456336,
                    -0.6394297505167038,
                    -0.44478513271614156,
                    -0.6271329841977935,
                    -0.46367320990230787,
                    0.873739624549611,
                    -0.14692250648146116,
                ],
                [
                    0.7424633502960205,
                    -0.14902812242507935,
                    -0.41369155049324036,
                    0.5053693056106567,
                ],
            ),
            (
                [
                    0.8939991629826931,
                    -0.10247864483353628,
                    -0.43619218693063067,
                    -0.44756464002267227,
                    -0.15807842535715472,
                    -0.8801687931516196,
                    0.021245931083859276,
                    0.9820943634853447,
                    -0.18718779773985145,
                ],
                [
                    0.7482088208198547,
                    -0.18378669023513794,
                    -0.13864655792713165,
                    0.6222404837608337,
                ],
            ),
            (
                [
                    -0.33972654508306177,
                    0.8657910241198572,
                    0.36741227132393817,
                    0.5760495433978581,
                    0.500342594309278,
                    -0.6463932331568614,
                    -0.7434734683343082,
                    -0.007949268730525982,
                    -0.6687181850447947,
                ],
                [0.4551507532596588, 0.7919576168060303, -0.20655855536460876, 0.35067710280418396],
            ),
        ];
        for (m, r) in cases {
            let q = mat2quat_f32(&m);
            let err = q.iter().zip(&r).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            // float32 results: equal to robosuite's up to a few float32 ulps.
            assert!(err < 5e-7, "{m:?}: {q:?} vs {r:?} ({err:e})");
            assert!(q.iter().all(|&x| x as f32 as f64 == x));
        }
    }

    #[test]
    fn object_pose_in_gripper_frame_matches_robosuite() {
        let (p, q) = obj_to_eef_pose(
            [-0.44571021493259133, -0.8337660045295152, 0.791888616500735],
            [0.5086029467265635, -0.21274213154152505, 0.38623232320104545, 0.7395190467884839],
            [-0.2934502898791038, 0.18319060789808694, -0.5293975366648389],
            [-0.5651511483732955, -0.7068940049462616, 0.017353224086759534, 0.42497518854301886],
        );
        let (rp, rq) = (
            [-0.059606486116211, -1.153227721133974, -1.2123093261224511],
            [0.90341717004776, 0.20524582266807556, -0.3284536600112915, 0.18392817676067352],
        );
        let ep = p.iter().zip(&rp).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let eq = q.iter().zip(&rq).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(ep < 1e-15, "{p:?} vs {rp:?}");
        assert!(eq < 5e-7, "{q:?} vs {rq:?}");
    }
}
