//! robosuite's `UniformRandomSampler` (utils/placement_samplers.py:126-303), drawing from the
//! env's own RNG.

use rand::rngs::StdRng;
use rand::RngExt;

use crate::math::Vec3;

/// How the sampler picks the rotation angle about its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rotation {
    /// `rotation=None`: U[0, 2π).
    Full,
    /// U[lo, hi).
    Range(f64, f64),
    Fixed(f64),
}

/// The object facts a sampler needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectExtent {
    pub horizontal_radius: f64,
    /// z of the object's bottom relative to its root body (negative).
    pub bottom_offset: f64,
    pub top_offset: f64,
    /// robosuite's `init_quat` (xyzw), combined with the sampled one when present.
    pub init_quat: Option<[f64; 4]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    pub x_range: [f64; 2],
    pub y_range: [f64; 2],
    pub rotation: Rotation,
    /// 0, 1, 2 for x, y, z.
    pub rotation_axis: usize,
    pub ensure_object_boundary_in_range: bool,
    pub ensure_valid_placement: bool,
    pub reference_pos: Vec3,
    pub z_offset: f64,
}

/// A placed object: position and MuJoCo-order (wxyz) quaternion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub pos: Vec3,
    pub quat_wxyz: [f64; 4],
    pub extent: ObjectExtent,
}

impl Sampler {
    /// Places one object, avoiding the horizontal footprints of `placed` when asked to.
    /// Returns `None` after robosuite's 5000 retries.
    pub fn sample(
        &self,
        obj: ObjectExtent,
        placed: &[Placement],
        rng: &mut StdRng,
    ) -> Option<Placement> {
        let r = obj.horizontal_radius;
        let range = |lo: f64, hi: f64| {
            if self.ensure_object_boundary_in_range {
                (lo + r, hi - r)
            } else {
                (lo, hi)
            }
        };
        let (x0, x1) = range(self.x_range[0], self.x_range[1]);
        let (y0, y1) = range(self.y_range[0], self.y_range[1]);
        for _ in 0..5000 {
            let x = uniform(rng, x0, x1) + self.reference_pos[0];
            let y = uniform(rng, y0, y1) + self.reference_pos[1];
            let z = self.z_offset + self.reference_pos[2] - obj.bottom_offset;
            let valid = !self.ensure_valid_placement
                || placed.iter().all(|p| {
                    let d = ((x - p.pos[0]).powi(2) + (y - p.pos[1]).powi(2)).sqrt();
                    !(d <= p.extent.horizontal_radius + r
                        && z - p.pos[2] <= p.extent.top_offset - obj.bottom_offset)
                });
            if valid {
                let angle = match self.rotation {
                    Rotation::Full => uniform(rng, 0.0, 2.0 * std::f64::consts::PI),
                    Rotation::Range(lo, hi) => uniform(rng, lo.min(hi), lo.max(hi)),
                    Rotation::Fixed(a) => a,
                };
                let mut q = [(angle / 2.0).cos(), 0.0, 0.0, 0.0];
                q[1 + self.rotation_axis] = (angle / 2.0).sin();
                if let Some(init) = obj.init_quat {
                    q = quat_multiply_f32(q, init);
                }
                return Some(Placement { pos: [x, y, z], quat_wxyz: q, extent: obj });
            }
        }
        None
    }
}

/// `np.random.uniform(low, high)`; a degenerate range returns `low`.
fn uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

/// robosuite applies its xyzw `quat_multiply` (which returns float32) to the sampler's *wxyz*
/// quaternion and the object's xyzw `init_quat` (placement_samplers.py:291-292), and writes the
/// result to qpos as wxyz. Reproduced literally on purpose.
pub fn quat_multiply_f32(q1: [f64; 4], q0: [f64; 4]) -> [f64; 4] {
    let [x0, y0, z0, w0] = q0;
    let [x1, y1, z1, w1] = q1;
    [
        x1 * w0 + y1 * z0 - z1 * y0 + w1 * x0,
        -x1 * z0 + y1 * w0 + z1 * x0 + w1 * y0,
        x1 * y0 - y1 * x0 + z1 * w0 + w1 * z0,
        -x1 * x0 - y1 * y0 - z1 * z0 + w1 * w0,
    ]
    .map(|v| v as f32 as f64)
}
