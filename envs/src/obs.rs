//! Observation dictionaries with robosuite's key order, and the policy state the official DGN code
//! builds from them.

/// An ordered key → vector map, like the `OrderedDict` robosuite returns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Obs {
    entries: Vec<(String, Vec<f64>)>,
}

impl Obs {
    pub fn push(&mut self, key: impl Into<String>, value: Vec<f64>) {
        self.entries.push((key.into(), value));
    }

    pub fn get(&self, key: &str) -> Option<&[f64]> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_slice())
    }

    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(k, _)| k.as_str())
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, &[f64])> {
        self.entries.iter().map(|(k, v)| (k.as_str(), v.as_slice()))
    }

    /// Concatenation of `keys`, in the order given.
    pub fn concat(&self, keys: &[&str]) -> Option<Vec<f64>> {
        let mut out = Vec::new();
        for k in keys {
            out.extend_from_slice(self.get(k)?);
        }
        Some(out)
    }
}

/// A newest-first stack of the last `n` frames, zero-padded at the start of an episode
/// (official code: `ibrl_utils.py:23-36`).
#[derive(Debug, Clone)]
pub struct FrameStack {
    n: usize,
    frames: std::collections::VecDeque<Vec<f32>>,
    dim: usize,
}

impl FrameStack {
    pub fn new(n: usize, dim: usize) -> FrameStack {
        FrameStack { n, frames: Default::default(), dim }
    }

    pub fn reset(&mut self, first: Vec<f32>) -> Vec<f32> {
        self.frames.clear();
        self.push(first)
    }

    pub fn push(&mut self, frame: Vec<f32>) -> Vec<f32> {
        assert_eq!(frame.len(), self.dim, "frame dimension");
        self.frames.push_front(frame);
        self.frames.truncate(self.n);
        let mut out = Vec::with_capacity(self.n * self.dim);
        for f in &self.frames {
            out.extend_from_slice(f);
        }
        out.resize(self.n * self.dim, 0.0);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stack_is_newest_first_and_zero_padded() {
        let mut s = FrameStack::new(3, 2);
        assert_eq!(s.reset(vec![1.0, 2.0]), vec![1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(s.push(vec![3.0, 4.0]), vec![3.0, 4.0, 1.0, 2.0, 0.0, 0.0]);
        s.push(vec![5.0, 6.0]);
        assert_eq!(s.push(vec![7.0, 8.0]), vec![7.0, 8.0, 5.0, 6.0, 3.0, 4.0]);
    }
}

/// robosuite's observable sampling timer (utils/observables.py:214-259), shared by all
/// observables at 20 Hz. Each physics substep, and each *forced* update, adds 2 ms; a sample is
/// taken at the first update of each 50 ms period. Float accumulation makes the period start drift,
/// so which substep's data an env step returns depends on how many forced updates preceded it:
/// after `env.reset()` (one) it is the last substep, after robomimic's `reset_to` (two) the one
/// before. Reproduced so that observations match robosuite's to the bit pattern of its clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsClock {
    dt: f64,
    period: f64,
    elapsed: f64,
    sampled: bool,
}

impl ObsClock {
    pub fn new(dt: f64, period: f64) -> ObsClock {
        ObsClock { dt, period, elapsed: 0.0, sampled: false }
    }

    /// `Observable.reset()` followed by `forced` forced updates.
    pub fn reset(&mut self, forced: usize) {
        self.elapsed = 0.0;
        self.sampled = false;
        for _ in 0..forced {
            self.update(true);
        }
    }

    /// One `Observable.update`; true when this update takes a sample.
    pub fn update(&mut self, force: bool) -> bool {
        self.elapsed += self.dt;
        let sample = (!self.sampled && self.period >= self.elapsed) || force;
        if sample {
            self.sampled = true;
        }
        if self.elapsed >= self.period {
            self.elapsed %= self.period;
            self.sampled = false;
        }
        sample
    }
}
