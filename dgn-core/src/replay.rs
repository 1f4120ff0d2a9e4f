//! The episode-granular replay of the official code (`rl/replay.py`, `common_utils/rela/*.cc`):
//!
//! * capacity counts **episodes** (1000), evicted first-in first-out;
//! * only finished episodes are inserted, so a running episode is never sampled;
//! * sampling is uniform over the stored transitions (`replay.cc:42-61` rejects `t ≥ len` after
//!   drawing an episode and a slot, which is the same distribution);
//! * n-step targets (`episode.cc:68-101`): `R_t = Σ_{j<n, t+j<T} γʲ r_{t+j}`,
//!   `bootstrap_t = γⁿ` if `t < T − n` else `0`, `s'_t = s_{min(T−1, t+n)}`. The final state `s_T`
//!   is never stored, so the last `n` transitions of **every** episode, time-outs included,
//!   bootstrap 0.

use std::collections::VecDeque;
use std::io::{self, Read, Write};

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::trajectory::Trajectory;

/// Replay hyper-parameters (`train_rl.py:40-41`, `replay_buffer_size` in every state YAML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReplayConfig {
    /// Episodes held; the oldest is evicted beyond this.
    pub capacity_episodes: usize,
    /// `n` of the n-step return.
    pub n_step: usize,
    /// Discount γ.
    pub gamma: f64,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        Self { capacity_episodes: 1000, n_step: 3, gamma: 0.99 }
    }
}

#[derive(Debug, Clone)]
struct Stored {
    traj: Trajectory,
    returns: Vec<f32>,
    bootstrap: Vec<f32>,
    next: Vec<usize>,
}

/// n-step returns, bootstrap factors and next-state indices of one episode.
pub fn n_step_targets(rewards: &[f32], n: usize, gamma: f64) -> (Vec<f32>, Vec<f32>, Vec<usize>) {
    let t_len = rewards.len();
    let mut returns = vec![0f32; t_len];
    let mut bootstrap = vec![0f32; t_len];
    let mut next = vec![0usize; t_len];
    for t in 0..t_len {
        let mut r = 0f64;
        for j in 0..n.min(t_len - t) {
            r += gamma.powi(j as i32) * rewards[t + j] as f64;
        }
        returns[t] = r as f32;
        bootstrap[t] = if t + n < t_len { gamma.powi(n as i32) as f32 } else { 0.0 };
        next[t] = (t + n).min(t_len - 1);
    }
    (returns, bootstrap, next)
}

/// A sampled minibatch, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Batch {
    /// Rows.
    pub size: usize,
    /// States, `size × obs_dim`.
    pub obs: Vec<f32>,
    /// Actions, `size × action_dim`.
    pub actions: Vec<f32>,
    /// n-step return `R_t`.
    pub rewards: Vec<f32>,
    /// `γⁿ` or `0`.
    pub bootstrap: Vec<f32>,
    /// The n-step next states.
    pub next_obs: Vec<f32>,
}

impl Batch {
    fn clear(&mut self) {
        *self = Batch::default();
    }
}

/// See the module docs.
#[derive(Debug, Clone)]
pub struct EpisodeReplay {
    cfg: ReplayConfig,
    episodes: VecDeque<Stored>,
    /// `starts[k]` = transitions before episode `k`; one extra entry for the total.
    starts: Vec<usize>,
}

impl EpisodeReplay {
    /// An empty replay.
    pub fn new(cfg: ReplayConfig) -> Self {
        assert!(cfg.capacity_episodes >= 1 && cfg.n_step >= 1);
        Self { cfg, episodes: VecDeque::new(), starts: vec![0] }
    }

    /// Its settings.
    pub fn config(&self) -> &ReplayConfig {
        &self.cfg
    }

    /// Inserts a finished episode, evicting the oldest beyond capacity. Empty episodes are
    /// ignored.
    pub fn add(&mut self, traj: Trajectory) {
        if traj.is_empty() {
            return;
        }
        let (returns, bootstrap, next) =
            n_step_targets(&traj.rewards, self.cfg.n_step, self.cfg.gamma);
        self.episodes.push_back(Stored { traj, returns, bootstrap, next });
        while self.episodes.len() > self.cfg.capacity_episodes {
            self.episodes.pop_front();
        }
        self.reindex();
    }

    fn reindex(&mut self) {
        self.starts.clear();
        self.starts.push(0);
        for e in &self.episodes {
            let last = *self.starts.last().unwrap();
            self.starts.push(last + e.traj.len());
        }
    }

    /// Episodes stored.
    pub fn episodes(&self) -> usize {
        self.episodes.len()
    }

    /// Transitions stored.
    pub fn transitions(&self) -> usize {
        *self.starts.last().unwrap()
    }

    /// The stored episodes, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Trajectory> {
        self.episodes.iter().map(|e| &e.traj)
    }

    /// Appends `n` uniformly drawn transitions to `batch`.
    pub fn sample_into(&self, rng: &mut impl Rng, n: usize, batch: &mut Batch) {
        let total = self.transitions();
        assert!(total > 0, "sampling an empty replay");
        for _ in 0..n {
            let i = rng.random_range(0..total);
            let k = self.starts.partition_point(|s| *s <= i) - 1;
            let e = &self.episodes[k];
            let t = i - self.starts[k];
            batch.obs.extend_from_slice(e.traj.obs_row(t));
            batch.actions.extend_from_slice(e.traj.action_row(t));
            batch.rewards.push(e.returns[t]);
            batch.bootstrap.push(e.bootstrap[t]);
            batch.next_obs.extend_from_slice(e.traj.obs_row(e.next[t]));
            batch.size += 1;
        }
    }

    /// A fresh batch of `n` transitions.
    pub fn sample(&self, rng: &mut impl Rng, n: usize) -> Batch {
        let mut b = Batch::default();
        self.sample_into(rng, n, &mut b);
        b
    }

    /// RLPD's symmetric sampling (`mix_rl_rate`, `train_rl.py:531-534`): `round(rate · n)` rows
    /// from `self`, the rest from `demos`; with no demo buffer all `n` come from `self`.
    pub fn sample_mixed(
        &self,
        demos: Option<&EpisodeReplay>,
        rate: f64,
        rng: &mut impl Rng,
        n: usize,
        batch: &mut Batch,
    ) {
        batch.clear();
        match demos {
            Some(d) if rate < 1.0 => {
                let online = (rate * n as f64).round() as usize;
                self.sample_into(rng, online, batch);
                d.sample_into(rng, n - online, batch);
            }
            _ => self.sample_into(rng, n, batch),
        }
    }

    /// Binary form for checkpoints: the episodes (targets are recomputed on load).
    pub fn write_to(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&(self.episodes.len() as u64).to_le_bytes())?;
        for e in &self.episodes {
            e.traj.write_to(w)?;
        }
        Ok(())
    }

    /// Reads what [`write_to`](Self::write_to) wrote into a replay with `cfg`.
    pub fn read_from(cfg: ReplayConfig, r: &mut impl Read) -> io::Result<EpisodeReplay> {
        let mut b = [0u8; 8];
        r.read_exact(&mut b)?;
        let n = u64::from_le_bytes(b) as usize;
        let mut replay = EpisodeReplay::new(cfg);
        for _ in 0..n {
            let traj = Trajectory::read_from(r)?;
            let (returns, bootstrap, next) =
                n_step_targets(&traj.rewards, replay.cfg.n_step, replay.cfg.gamma);
            replay.episodes.push_back(Stored { traj, returns, bootstrap, next });
        }
        replay.reindex();
        Ok(replay)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream_rng, Stream};

    fn episode(len: usize, tag: f32, success: bool) -> Trajectory {
        let mut t = Trajectory::new(1, 1);
        for i in 0..len {
            let r = if success && i + 1 == len { 1.0 } else { 0.0 };
            t.push(&[tag + i as f32], &[tag], r);
        }
        t.success = success;
        t
    }

    #[test]
    fn n_step_returns_and_bootstrap_masks() {
        let g = 0.99f64;
        let (r, b, next) = n_step_targets(&[0.0, 0.0, 0.0, 0.0, 1.0], 3, g);
        // t = 2: r₂ + γ r₃ + γ² r₄ = γ²; t = 4: r₄ = 1.
        let want = [0.0, 0.0, g * g, g, 1.0];
        for (x, w) in r.iter().zip(want) {
            assert!((*x as f64 - w).abs() < 1e-7, "{r:?}");
        }
        // Only t < T − n = 2 bootstraps; the last 3 steps (a success or a time-out alike) do not.
        let g3 = g.powi(3) as f32;
        assert_eq!(b, vec![g3, g3, 0.0, 0.0, 0.0]);
        assert_eq!(next, vec![3, 4, 4, 4, 4]);
        // Episodes shorter than n never bootstrap, and their returns stop at the end.
        let (r, b, _) = n_step_targets(&[0.5, 1.0], 3, g);
        assert_eq!(b, vec![0.0, 0.0]);
        assert!((r[0] as f64 - (0.5 + g)).abs() < 1e-7);
    }

    #[test]
    fn capacity_is_in_episodes_and_eviction_is_fifo() {
        let cfg = ReplayConfig { capacity_episodes: 3, ..Default::default() };
        let mut rb = EpisodeReplay::new(cfg);
        for k in 0..5 {
            rb.add(episode(2 + k, 100.0 * k as f32, false));
        }
        assert_eq!(rb.episodes(), 3);
        assert_eq!(rb.transitions(), 4 + 5 + 6);
        let tags: Vec<f32> = rb.iter().map(|t| t.actions[0]).collect();
        assert_eq!(tags, vec![200.0, 300.0, 400.0]);
    }

    #[test]
    fn sampling_is_uniform_over_transitions_and_consistent() {
        let mut rb = EpisodeReplay::new(ReplayConfig::default());
        rb.add(episode(10, 0.0, true));
        rb.add(episode(30, 1000.0, false));
        let mut rng = stream_rng(0, Stream::Update, 0);
        let b = rb.sample(&mut rng, 40_000);
        let long = b.actions.iter().filter(|a| **a > 500.0).count() as f64 / 40_000.0;
        // P = 30/40 = 0.75; 5 standard errors = 5·√(0.75·0.25/40000) ≈ 0.011.
        assert!((long - 0.75).abs() < 0.011, "{long}");
        for i in 0..b.size {
            let (s, s2, a) = (b.obs[i], b.next_obs[i], b.actions[i]);
            let t = s - a; // the state encodes its step index
            let len = if a > 500.0 { 30.0 } else { 10.0 };
            assert_eq!(s2 - a, (t + 3.0).min(len - 1.0));
            assert_eq!(b.bootstrap[i] == 0.0, t >= len - 3.0);
        }
    }

    #[test]
    fn mixed_batches_split_evenly() {
        let mut online = EpisodeReplay::new(ReplayConfig::default());
        online.add(episode(50, 0.0, false));
        let mut demos = EpisodeReplay::new(ReplayConfig::default());
        demos.add(episode(50, 1000.0, true));
        let mut rng = stream_rng(0, Stream::Update, 1);
        let mut b = Batch::default();
        online.sample_mixed(Some(&demos), 0.5, &mut rng, 256, &mut b);
        assert_eq!(b.size, 256);
        assert_eq!(b.actions[..128].iter().filter(|a| **a > 500.0).count(), 0);
        assert_eq!(b.actions[128..].iter().filter(|a| **a > 500.0).count(), 128);
        online.sample_mixed(None, 0.5, &mut rng, 256, &mut b);
        assert_eq!(b.actions.iter().filter(|a| **a > 500.0).count(), 0);
    }

    #[test]
    fn binary_round_trip_keeps_targets() {
        let mut rb = EpisodeReplay::new(ReplayConfig::default());
        rb.add(episode(7, 0.0, true));
        rb.add(episode(4, 50.0, false));
        let mut buf = Vec::new();
        rb.write_to(&mut buf).unwrap();
        let back = EpisodeReplay::read_from(ReplayConfig::default(), &mut buf.as_slice()).unwrap();
        let (mut r1, mut r2) = (stream_rng(3, Stream::Update, 3), stream_rng(3, Stream::Update, 3));
        assert_eq!(rb.sample(&mut r1, 64), back.sample(&mut r2, 64));
    }
}
