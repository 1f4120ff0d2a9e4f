//! Episodes and demonstrations as the learners see them: plain `f32` rows, no simulator types.

use std::io::{self, Read, Write};

/// One episode or demonstration: the policy state `s_t` before action `a_t`, and reward `r_t`
/// after it, for `t = 0..len`. The final state `s_T` is not stored (the official replay never
/// stores it either, see [`crate::advanced::replay`]).
#[derive(Debug, Clone, PartialEq)]
///
/// A demo is one of these, built with [`new`](Self::new) and [`push`](Self::push) from the
/// states the env returned and the expert's actions. Set `success` for a demo that solved the
/// task; with the default [`DemoCut`](crate::DemoCut) its rewards must reach 1.
pub struct Trajectory {
    /// The state dimension.
    pub obs_dim: usize,
    /// The action dimension.
    pub action_dim: usize,
    /// `len × obs_dim`, row-major.
    pub obs: Vec<f32>,
    /// `len × action_dim`, row-major.
    pub actions: Vec<f32>,
    /// `len` rewards, `r_t` after `a_t`.
    pub rewards: Vec<f32>,
    /// The task was solved in this episode.
    pub success: bool,
}

impl Trajectory {
    /// An empty trajectory.
    pub fn new(obs_dim: usize, action_dim: usize) -> Self {
        Self {
            obs_dim,
            action_dim,
            obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            success: false,
        }
    }

    /// Appends `(s_t, a_t, r_t)`.
    ///
    /// # Panics
    /// If `obs` or `action` has the wrong length.
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32) {
        assert_eq!(obs.len(), self.obs_dim, "state dimension");
        assert_eq!(action.len(), self.action_dim, "action dimension");
        self.obs.extend_from_slice(obs);
        self.actions.extend_from_slice(action);
        self.rewards.push(reward);
    }

    /// Steps stored.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// No steps stored.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// `s_t`.
    pub fn obs_row(&self, t: usize) -> &[f32] {
        &self.obs[t * self.obs_dim..(t + 1) * self.obs_dim]
    }

    /// `a_t`.
    pub fn action_row(&self, t: usize) -> &[f32] {
        &self.actions[t * self.action_dim..(t + 1) * self.action_dim]
    }

    /// The demo as the official replay preload keeps it: cut right after its first `reward == 1`
    /// step (`terminals = rewards`, `rl/replay.py:247-249, 294-297`). `None` if no step is
    /// rewarded.
    pub(crate) fn truncated_at_first_reward(&self) -> Option<Trajectory> {
        let end = self.rewards.iter().position(|r| *r >= 1.0)? + 1;
        Some(Trajectory {
            obs_dim: self.obs_dim,
            action_dim: self.action_dim,
            obs: self.obs[..end * self.obs_dim].to_vec(),
            actions: self.actions[..end * self.action_dim].to_vec(),
            rewards: self.rewards[..end].to_vec(),
            success: true,
        })
    }

    /// Little-endian binary form (for checkpoints).
    pub(crate) fn write_to(&self, w: &mut impl Write) -> io::Result<()> {
        for v in [self.obs_dim, self.action_dim, self.len(), self.success as usize] {
            w.write_all(&(v as u64).to_le_bytes())?;
        }
        for x in self.obs.iter().chain(&self.actions).chain(&self.rewards) {
            w.write_all(&x.to_le_bytes())?;
        }
        Ok(())
    }

    /// Reads what [`write_to`](Self::write_to) wrote.
    pub(crate) fn read_from(r: &mut impl Read) -> io::Result<Trajectory> {
        let mut u = [0u64; 4];
        for v in &mut u {
            let mut b = [0u8; 8];
            r.read_exact(&mut b)?;
            *v = u64::from_le_bytes(b);
        }
        let [obs_dim, action_dim, len, success] = u.map(|v| v as usize);
        if obs_dim > 1 << 20 || action_dim > 1 << 10 || len > 1 << 24 || success > 1 {
            return Err(io::Error::new(io::ErrorKind::InvalidData, "corrupt trajectory header"));
        }
        let mut floats = |n: usize| -> io::Result<Vec<f32>> {
            let mut bytes = vec![0u8; 4 * n];
            r.read_exact(&mut bytes)?;
            Ok(bytes.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect())
        };
        Ok(Trajectory {
            obs_dim,
            action_dim,
            obs: floats(len * obs_dim)?,
            actions: floats(len * action_dim)?,
            rewards: floats(len)?,
            success: success == 1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo(rewards: &[f32]) -> Trajectory {
        let mut t = Trajectory::new(2, 1);
        for (i, r) in rewards.iter().enumerate() {
            t.push(&[i as f32, -(i as f32)], &[0.1 * i as f32], *r);
        }
        t
    }

    #[test]
    fn demos_are_cut_after_their_first_reward() {
        let cut = demo(&[0.0, 0.0, 1.0, 1.0, 0.0]).truncated_at_first_reward().unwrap();
        assert_eq!(cut.len(), 3);
        assert_eq!(cut.rewards, vec![0.0, 0.0, 1.0]);
        assert_eq!(cut.obs_row(2), &[2.0, -2.0]);
        assert_eq!(cut.actions.len(), 3);
        assert!(cut.success);
        assert!(demo(&[0.0, 0.0]).truncated_at_first_reward().is_none());
    }

    #[test]
    fn binary_round_trip_and_truncation_error() {
        let t = demo(&[0.0, 1.0]);
        let mut buf = Vec::new();
        t.write_to(&mut buf).unwrap();
        assert_eq!(Trajectory::read_from(&mut buf.as_slice()).unwrap(), t);
        let short = &buf[..buf.len() - 3];
        assert!(Trajectory::read_from(&mut &short[..]).is_err());
    }
}
