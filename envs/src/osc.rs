//! robosuite 1.4.1's `OSC_POSE` operational-space controller (`controllers/osc.py`), fixed
//! impedance, delta input, no interpolation, position and orientation uncoupled.
//!
//! The goal is set once per policy step from a delta on the current end-effector pose; torques are
//! recomputed every physics substep against that goal:
//!
//! F = Λₚ (kₚ eₚ − k_d v),  T = Λᵣ (kₚ eᵣ − k_d ω),  τ = Jᵀ [F; T] + bias + Nᵀ M (10 (q₀ − q) − 2√10 q̇)
//!
//! with Λₚ = pinv(Jₚ M⁻¹ Jₚᵀ), Λᵣ = pinv(Jᵣ M⁻¹ Jᵣᵀ), N = I − M⁻¹ Jᵀ pinv(J M⁻¹ Jᵀ) J and q₀ the
//! arm pose when the controller was built.

use nalgebra::{SMatrix, SVector};

use crate::math::{self, Mat3, Vec3};
use crate::sim::{Data, SimResult};

type M7 = SMatrix<f64, 7, 7>;
type M6x7 = SMatrix<f64, 6, 7>;
type V7 = SVector<f64, 7>;

/// Controller settings; defaults are `controllers/config/osc_pose.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OscConfig {
    /// Stiffness for the 3 position and 3 orientation axes.
    pub kp: [f64; 6],
    /// 1 = critically damped: k_d = 2 √kₚ ζ.
    pub damping_ratio: f64,
    /// Largest position delta per policy step, metres (input ±1 maps to ±this).
    pub max_dpos: f64,
    /// Largest rotation delta per policy step, radians of axis-angle.
    pub max_drot: f64,
    /// Nullspace joint stiffness (hard-coded in control_utils.nullspace_torques).
    pub nullspace_kp: f64,
}

impl Default for OscConfig {
    fn default() -> Self {
        OscConfig {
            kp: [150.0; 6],
            damping_ratio: 1.0,
            max_dpos: 0.05,
            max_drot: 0.5,
            nullspace_kp: 10.0,
        }
    }
}

/// What `update()` reads from the simulation.
#[derive(Debug, Clone)]
struct ArmState {
    ee_pos: Vec3,
    ee_ori: Mat3,
    ee_vel: [f64; 6],
    q: V7,
    qd: V7,
    jac: M6x7,
    mass: M7,
}

/// The controller for one 7-dof arm.
#[derive(Debug, Clone)]
pub struct Osc {
    cfg: OscConfig,
    kd: [f64; 6],
    site: usize,
    qpos_idx: [usize; 7],
    dof_idx: [usize; 7],
    initial_joint: V7,
    goal_pos: Vec3,
    goal_ori: Mat3,
    state: ArmState,
    /// robosuite's `new_update`: false right after construction, so the first goal and the first
    /// substep's torques use the construction-time snapshot (base_controller.py:87-102, 138).
    fresh: bool,
    jacp: Vec<f64>,
    jacr: Vec<f64>,
    full_m: Vec<f64>,
    /// Run `mj_forward` at each fresh update, as robosuite's `update()` does
    /// (base_controller.py:139). Needed only to reproduce robosuite's call order bit for bit.
    pub forward_in_update: bool,
    /// Compute the operational-space matrices as robosuite's numpy does (LU inverse of M, SVD
    /// pseudo-inverses, the dense nullspace matrix): bit-faithful, needed only to replay robosuite
    /// to rounding (`PhysicsOrder::Robosuite`). Off: the same torques by Cholesky solves, exact in
    /// exact arithmetic (see [`Osc::torques`]) and about 10× cheaper.
    pub numpy_linalg: bool,
}

impl Osc {
    /// Builds the controller from the current simulation state, which must have kinematics
    /// computed (`forward`). Like robosuite, this pose becomes the nullspace target and the goal.
    pub fn new(
        cfg: OscConfig,
        data: &mut Data,
        site: usize,
        qpos_idx: [usize; 7],
        dof_idx: [usize; 7],
    ) -> SimResult<Osc> {
        let nv = data.model().nv();
        let kd = cfg.kp.map(|k| 2.0 * k.sqrt() * cfg.damping_ratio);
        let placeholder = ArmState {
            ee_pos: [0.0; 3],
            ee_ori: [0.0; 9],
            ee_vel: [0.0; 6],
            q: V7::zeros(),
            qd: V7::zeros(),
            jac: M6x7::zeros(),
            mass: M7::zeros(),
        };
        let mut osc = Osc {
            cfg,
            kd,
            site,
            qpos_idx,
            dof_idx,
            initial_joint: V7::zeros(),
            goal_pos: [0.0; 3],
            goal_ori: [0.0; 9],
            state: placeholder,
            fresh: true,
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
            full_m: vec![0.0; nv * nv],
            forward_in_update: false,
            numpy_linalg: false,
        };
        osc.update(data)?;
        osc.initial_joint = osc.state.q;
        osc.goal_pos = osc.state.ee_pos;
        osc.goal_ori = osc.state.ee_ori;
        Ok(osc)
    }

    pub fn config(&self) -> &OscConfig {
        &self.cfg
    }

    /// The nullspace target: the arm pose at construction.
    pub fn initial_joint(&self) -> [f64; 7] {
        self.initial_joint.into()
    }

    pub fn goal(&self) -> (Vec3, Mat3) {
        (self.goal_pos, self.goal_ori)
    }

    fn update(&mut self, data: &mut Data) -> SimResult<()> {
        if !self.fresh {
            return Ok(());
        }
        if self.forward_in_update {
            data.forward()?;
        }
        let nv = data.model().nv();
        data.jac_site(self.site, &mut self.jacp, &mut self.jacr)?;
        data.full_mass_matrix(&mut self.full_m)?;
        let (qpos, qvel) = (data.qpos(), data.qvel());
        let s = &mut self.state;
        s.ee_pos = data.site_xpos(self.site);
        s.ee_ori = data.site_xmat(self.site);
        for r in 0..3 {
            // Site velocity uses the full-dof Jacobian, as get_site_xvelp does.
            s.ee_vel[r] = (0..nv).map(|c| self.jacp[r * nv + c] * qvel[c]).sum();
            s.ee_vel[3 + r] = (0..nv).map(|c| self.jacr[r * nv + c] * qvel[c]).sum();
        }
        for (j, &d) in self.dof_idx.iter().enumerate() {
            s.q[j] = qpos[self.qpos_idx[j]];
            s.qd[j] = qvel[d];
            for r in 0..3 {
                s.jac[(r, j)] = self.jacp[r * nv + d];
                s.jac[(3 + r, j)] = self.jacr[r * nv + d];
            }
            for (k, &d2) in self.dof_idx.iter().enumerate() {
                s.mass[(j, k)] = self.full_m[d * nv + d2];
            }
        }
        self.fresh = false;
        Ok(())
    }

    /// Sets the goal from a 6-d delta action in [-1, 1] (clipped), once per policy step
    /// (osc.py:202-276). An all-zero rotation delta keeps the previous goal orientation.
    pub fn set_goal(&mut self, data: &mut Data, delta: &[f64]) -> SimResult<()> {
        self.update(data)?;
        let scale = |i: usize| if i < 3 { self.cfg.max_dpos } else { self.cfg.max_drot };
        let d: [f64; 6] = std::array::from_fn(|i| delta[i].clamp(-1.0, 1.0) * scale(i));
        let drot = [d[3], d[4], d[5]];
        // `math.isclose(x, 0.0)` with default tolerances is true only for exact zeros (osc.py:259).
        if drot.iter().any(|&x| x != 0.0) {
            let r = math::quat2mat_numba(math::axisangle2quat(drot));
            self.goal_ori = math::matmul(&r, &self.state.ee_ori);
        }
        self.goal_pos = math::add([d[0], d[1], d[2]], self.state.ee_pos);
        Ok(())
    }

    /// Joint torques for the current substep (osc.py:278-357), before clipping. `bias` is the
    /// arm's `qfrc_bias`, read live as robosuite's `torque_compensation` property does.
    ///
    /// With [`numpy_linalg`](Self::numpy_linalg) off the same torques are computed without any
    /// inverse, exactly in exact arithmetic wherever robosuite's are defined by inverses (M is
    /// SPD, as every MuJoCo mass matrix is, and J has full row rank, so that J M⁻¹ Jᵀ and its two
    /// diagonal blocks are SPD and `pinv` = `inv`): with u = kₙ (q₀ − q) − kᵥ q̇ robosuite's
    /// nullspace term is Nᵀ M u = (I − Jᵀ Λ J M⁻¹) M u = M u − Jᵀ Λ J u (Λ = (J M⁻¹ Jᵀ)⁻¹ is
    /// symmetric), so
    ///
    /// τ = Jᵀ ([Λₚ F; Λᵣ T] − Λ J u) + bias + M u,
    ///
    /// where Λₚ F, Λᵣ T and Λ J u are Cholesky solves: M = L Lᵀ, Y = L⁻¹ Jᵀ, A = J M⁻¹ Jᵀ = Yᵀ Y,
    /// A = Lₐ Lₐᵀ, whose leading 3×3 block factors Aₚₚ = Jₚ M⁻¹ Jₚᵀ too, and one 3×3 Cholesky of
    /// Aᵣᵣ. Results differ from numpy's at rounding level. Where a factorisation meets a
    /// non-positive pivot (a singular arm configuration, or M not numerically SPD) this falls
    /// back to numpy's formulation for that substep, so the pseudo-inverse semantics at rank
    /// deficiency are kept.
    pub fn torques(&mut self, data: &mut Data) -> SimResult<[f64; 7]> {
        self.update(data)?;
        let s = &self.state;
        let (kp, kd) = (&self.cfg.kp, &self.kd);
        let ep = math::sub(self.goal_pos, s.ee_pos);
        let eo = math::orientation_error(&self.goal_ori, &s.ee_ori);
        let force: [f64; 3] = std::array::from_fn(|i| kp[i] * ep[i] - kd[i] * s.ee_vel[i]);
        let torque: [f64; 3] =
            std::array::from_fn(|i| kp[3 + i] * eo[i] - kd[3 + i] * s.ee_vel[3 + i]);
        let qfrc_bias = data.qfrc_bias();
        let bias = V7::from_fn(|j, _| qfrc_bias[self.dof_idx[j]]);
        let kv = self.cfg.nullspace_kp.sqrt() * 2.0;
        let u = (self.initial_joint - s.q) * self.cfg.nullspace_kp - s.qd * kv;
        let tau = match (!self.numpy_linalg).then(|| cholesky_torques(s, force, torque, &u)) {
            Some(Some(t)) => t + bias,
            _ => numpy_torques(s, force, torque, &u, &bias),
        };
        // base_controller.run_controller re-arms the update flag.
        self.fresh = true;
        Ok(tau.into())
    }
}

/// robosuite's own formulation (control_utils.py:43-82, osc.py:330-357): numpy `inv`, then
/// `pinv` with rcond 1e-15, the dense nullspace matrix, in numpy's evaluation order.
fn numpy_torques(s: &ArmState, force: [f64; 3], torque: [f64; 3], u: &V7, bias: &V7) -> V7 {
    let m_inv = s.mass.try_inverse().unwrap_or_else(|| pinv7(s.mass));
    let jp = s.jac.fixed_rows::<3>(0).into_owned();
    let jr = s.jac.fixed_rows::<3>(3).into_owned();
    let lambda_full = pinv6(s.jac * m_inv * s.jac.transpose());
    let lambda_pos = pinv3(jp * m_inv * jp.transpose());
    let lambda_ori = pinv3(jr * m_inv * jr.transpose());
    let jbar = m_inv * s.jac.transpose() * lambda_full;
    let nullspace = M7::identity() - jbar * s.jac;

    let mut wrench = SVector::<f64, 6>::zeros();
    wrench.fixed_rows_mut::<3>(0).copy_from(&(lambda_pos * SVector::<f64, 3>::from(force)));
    wrench.fixed_rows_mut::<3>(3).copy_from(&(lambda_ori * SVector::<f64, 3>::from(torque)));
    let pose = s.mass * u;
    s.jac.transpose() * wrench + bias + nullspace.transpose() * pose
}

/// τ − bias by Cholesky solves (see [`Osc::torques`]); `None` at a non-positive pivot.
#[allow(clippy::needless_range_loop)] // index-style linear algebra reads clearer
fn cholesky_torques(s: &ArmState, force: [f64; 3], torque: [f64; 3], u: &V7) -> Option<V7> {
    let m: [[f64; 7]; 7] = std::array::from_fn(|i| std::array::from_fn(|j| s.mass[(i, j)]));
    let l = cholesky(&m)?;
    // Y = L⁻¹ Jᵀ, column k by forward substitution on row k of J.
    let mut y = [[0.0; 6]; 7];
    for k in 0..6 {
        for i in 0..7 {
            let mut v = s.jac[(k, i)];
            for j in 0..i {
                v -= l[i][j] * y[j][k];
            }
            y[i][k] = v / l[i][i];
        }
    }
    // A = Yᵀ Y = J M⁻¹ Jᵀ.
    let a: [[f64; 6]; 6] =
        std::array::from_fn(|r| std::array::from_fn(|c| (0..7).map(|i| y[i][r] * y[i][c]).sum()));
    let la = cholesky(&a)?;
    // Λₚ F: Aₚₚ's factor is the leading block of A's.
    let lp: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| la[i][j]));
    let ar: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| a[3 + i][3 + j]));
    let lr = cholesky(&ar)?;
    let wp = chol_solve(&lp, force);
    let wr = chol_solve(&lr, torque);
    // Λ J u.
    let ju: [f64; 6] = std::array::from_fn(|k| (0..7).map(|i| s.jac[(k, i)] * u[i]).sum());
    let lju = chol_solve(&la, ju);
    let w: [f64; 6] = std::array::from_fn(|k| if k < 3 { wp[k] } else { wr[k - 3] } - lju[k]);
    let mu = s.mass * u;
    Some(V7::from_fn(|i, _| (0..6).map(|k| s.jac[(k, i)] * w[k]).sum::<f64>() + mu[i]))
}

/// Lower Cholesky factor of a symmetric matrix (only its lower triangle is read); `None` unless
/// every pivot is positive and finite.
#[allow(clippy::needless_range_loop)] // index-style linear algebra reads clearer
fn cholesky<const N: usize>(a: &[[f64; N]; N]) -> Option<[[f64; N]; N]> {
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..N {
            let mut v = a[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / d;
        }
    }
    Some(l)
}

/// x = (L Lᵀ)⁻¹ b.
#[allow(clippy::needless_range_loop)] // index-style linear algebra reads clearer
fn chol_solve<const N: usize>(l: &[[f64; N]; N], b: [f64; N]) -> [f64; N] {
    let mut x = b;
    for i in 0..N {
        for k in 0..i {
            x[i] -= l[i][k] * x[k];
        }
        x[i] /= l[i][i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            x[i] -= l[k][i] * x[k];
        }
        x[i] /= l[i][i];
    }
    x
}

/// Moore-Penrose pseudo-inverse with numpy's default cutoff (singular values ≤ 1e-15 σ_max → 0).
macro_rules! pinv_fn {
    ($name:ident, $n:literal) => {
        fn $name(a: SMatrix<f64, $n, $n>) -> SMatrix<f64, $n, $n> {
            let svd = a.svd(true, true);
            let cutoff = 1e-15 * svd.singular_values.max();
            svd.pseudo_inverse(cutoff).expect("SVD computed with U and V")
        }
    };
}
pinv_fn!(pinv3, 3);
pinv_fn!(pinv6, 6);
pinv_fn!(pinv7, 7);

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random arm state: SPD mass matrix, full-rank Jacobian.
    fn state(seed: u64) -> (ArmState, [f64; 3], [f64; 3], V7) {
        let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut r = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let a = M7::from_fn(|_, _| r());
        let mass = a * a.transpose() * 0.5 + M7::identity() * 0.1;
        let jac = M6x7::from_fn(|_, _| r());
        let s = ArmState {
            ee_pos: [0.0; 3],
            ee_ori: [0.0; 9],
            ee_vel: [0.0; 6],
            q: V7::zeros(),
            qd: V7::zeros(),
            jac,
            mass,
        };
        let (f, t) = ([r() * 10.0, r() * 10.0, r() * 10.0], [r(), r(), r()]);
        (s, f, t, V7::from_fn(|_, _| r()))
    }

    /// The Cholesky formulation equals numpy's to rounding on well-conditioned states.
    #[test]
    fn cholesky_torques_match_numpy_formulation() {
        for seed in 0..200 {
            let (s, f, t, u) = state(seed);
            let bias = V7::from_fn(|i, _| i as f64);
            let numpy = numpy_torques(&s, f, t, &u, &bias);
            let chol = cholesky_torques(&s, f, t, &u).expect("SPD") + bias;
            let err = (numpy - chol).amax() / numpy.amax();
            assert!(err < 1e-9, "seed {seed}: relative difference {err:.3e}");
        }
    }

    /// A rank-deficient Jacobian has no Cholesky factorisation of J M⁻¹ Jᵀ: numpy's pinv path
    /// is taken instead.
    #[test]
    fn singular_jacobian_falls_back() {
        let (mut s, f, t, u) = state(7);
        for c in 0..7 {
            s.jac[(5, c)] = s.jac[(4, c)];
        }
        assert!(cholesky_torques(&s, f, t, &u).is_none());
    }
}
