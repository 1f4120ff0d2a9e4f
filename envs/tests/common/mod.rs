//! Helpers the `envs` integration tests share.

use envs::{Obs, RobosuiteEnv};

/// Bit patterns of everything an episode carries forward or reports: time, qpos, qvel, the
/// solver warm start, the controls, the contact count, and every observation. Two envs that
/// agree on these after every step ran the same physics, bit for bit.
pub fn step_bits(env: &RobosuiteEnv, obs: &Obs) -> Vec<u64> {
    let d = env.data();
    let mut v: Vec<u64> = env.state().iter().map(|x| x.to_bits()).collect();
    v.extend(d.qacc_warmstart().iter().map(|x| x.to_bits()));
    v.extend(d.ctrl().iter().map(|x| x.to_bits()));
    v.push(d.ncon() as u64);
    for (_, o) in obs.iter() {
        v.extend(o.iter().map(|x| x.to_bits()));
    }
    v
}
