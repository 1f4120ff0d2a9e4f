//! `diag.csv`: what IQL's and RFT's learners do, update by update, to say why a baseline fails
//! (issue 23: IQL at 0 % and RFT collapsing on Lift). Long format, one value a row,
//! `phase,update,step,metric,value`, so any metric can be added without a format change and
//! read with one `groupby`.
//!
//! - IQL, `phase = offline` every 500 of its offline updates and `phase = online` on the
//!   [`online_due`] schedule: per action dimension `d`, the actor's log σ quantiles on the
//!   demo states (`log_std_q10_d`, `_q50_`, `_q90_`), the share of them at the lower clamp
//!   (`log_std_pinned_d`), the count of saturated means |μ| ≥ 1 − 1e-6 (`mu_saturated_d`), and
//!   the update's own AWR numbers (`adv_mean`, `weight_mean`, `actor_loss`, `v_loss`,
//!   `q_loss`) where an update came with them.
//! - RFT, `phase = online`: the dynamic `ratio`, the clamped BC MSE on the BC batch
//!   (`bc_mse`), the BC term `bc_coef · ratio · bc_mse` (`bc_term`), the whole actor loss
//!   (`actor_loss`) and its critic part `actor_loss − bc_term` (`q_term`).
//!
//! Nothing here draws from an RNG or touches a net, so a run trains the same with it. A resumed
//! run appends, so rows past its last checkpoint can appear twice.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use crate::iql::{IqlAgent, IqlStats};
use crate::nets::GaussianActor;
use crate::tensors::{host, matrix};

pub(crate) const HEADER: &str = "phase,update,step,metric,value";

/// The lower bound of "saturated": the executed actions' clamp, ±(1 − 1e-6).
const SATURATED: f32 = 1.0 - 1e-6;

/// Online updates that are logged: every one of the first 100 (where the first online batches
/// act on the pretrained actor), every 25th to 1000, every 250th to 5000, then every 1000th.
pub fn online_due(update: u64) -> bool {
    match update {
        0..100 => true,
        100..1000 => update.is_multiple_of(25),
        1000..5000 => update.is_multiple_of(250),
        _ => update.is_multiple_of(1000),
    }
}

/// `diag.csv` of one run.
pub(crate) struct DiagLog {
    file: BufWriter<File>,
    path: PathBuf,
}

impl DiagLog {
    /// A fresh run (`keep = None`) starts the file over. A resumed run keeps the rows `keep`
    /// takes (by update and step: those logged up to its checkpoint or pretraining point) and
    /// drops those a killed attempt wrote after it, which the resumed run writes again; then it
    /// appends.
    pub fn open(path: &Path, keep: Option<&dyn Fn(u64, u64) -> bool>) -> std::io::Result<DiagLog> {
        let mut kept = format!("{HEADER}\n");
        if let Some(keep) = keep {
            let old = std::fs::read_to_string(path).unwrap_or_default();
            for line in old.lines().skip(1) {
                let mut f = line.split(',').skip(1).map(|x| x.parse::<u64>().ok());
                if let (Some(Some(update)), Some(Some(step))) = (f.next(), f.next()) {
                    if keep(update, step) {
                        kept.push_str(line);
                        kept.push('\n');
                    }
                }
            }
        }
        let tmp = path.with_extension("csv.tmp");
        std::fs::write(&tmp, kept)?;
        std::fs::rename(&tmp, path)?;
        let file = OpenOptions::new().append(true).open(path)?;
        Ok(DiagLog { file: BufWriter::new(file), path: path.to_path_buf() })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One row per value, flushed, so a killed run keeps what it logged.
    pub fn rows(
        &mut self,
        phase: &str,
        update: u64,
        step: u64,
        values: &[(String, f64)],
    ) -> std::io::Result<()> {
        for (k, v) in values {
            writeln!(self.file, "{phase},{update},{step},{k},{v:.6e}")?;
        }
        self.file.flush()
    }
}

/// The actor's log σ and μ on `probe` (row-major states): see the module docs.
pub fn gaussian_actor_stats(
    actor: &GaussianActor,
    probe: &[f32],
    log_std_min: f64,
) -> Vec<(String, f64)> {
    let (obs_dim, action_dim) = actor.dims();
    let rows = probe.len() / obs_dim;
    if rows == 0 {
        return Vec::new();
    }
    let dev = crate::device::host_device();
    let (mean, log_std) = actor.forward(matrix(probe, rows, obs_dim, &dev));
    let (mean, log_std) = (host(mean), host(log_std));
    let pinned_at = log_std_min as f32 + 1e-6;
    let mut out = Vec::new();
    for d in 0..action_dim {
        let mut s: Vec<f32> = (0..rows).map(|r| log_std[r * action_dim + d]).collect();
        s.sort_by(f32::total_cmp);
        let q = |p: f64| s[((rows - 1) as f64 * p).round() as usize] as f64;
        let pinned = s.iter().filter(|&&x| x <= pinned_at).count() as f64 / rows as f64;
        let saturated =
            (0..rows).filter(|r| mean[r * action_dim + d].abs() >= SATURATED).count() as f64;
        out.push((format!("log_std_q10_{d}"), q(0.1)));
        out.push((format!("log_std_q50_{d}"), q(0.5)));
        out.push((format!("log_std_q90_{d}"), q(0.9)));
        out.push((format!("log_std_pinned_{d}"), pinned));
        out.push((format!("mu_saturated_{d}"), saturated));
    }
    out
}

/// IQL's row set: its actor on the probe states, and the update's own numbers when there was
/// one (offline update 0 is logged before any).
pub fn iql_values(q: &IqlAgent, probe: &[f32], update: Option<&IqlStats>) -> Vec<(String, f64)> {
    let mut v = gaussian_actor_stats(&q.policy(), probe, q.cfg.log_std_min);
    v.extend(update.map(iql_update_stats).unwrap_or_default());
    v
}

/// An IQL update's own numbers.
pub fn iql_update_stats(s: &IqlStats) -> Vec<(String, f64)> {
    [
        ("adv_mean", s.adv_mean),
        ("weight_mean", s.weight_mean),
        ("actor_loss", s.actor_loss),
        ("v_loss", s.v_loss),
        ("q_loss", s.q_loss),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// An RFT update's actor loss split into its critic and BC terms.
pub fn rft_update_stats(
    ratio: f64,
    bc_mse: f64,
    bc_coef: f64,
    actor_loss: f64,
) -> Vec<(String, f64)> {
    let bc_term = bc_coef * ratio * bc_mse;
    [
        ("ratio", ratio),
        ("bc_mse", bc_mse),
        ("bc_term", bc_term),
        ("actor_loss", actor_loss),
        ("q_term", actor_loss - bc_term),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_online_schedule_is_dense_first() {
        let logged: Vec<u64> = (0..30_000).filter(|&k| online_due(k)).collect();
        assert_eq!(&logged[..3], &[0, 1, 2]);
        assert!(logged.contains(&99) && !logged.contains(&101) && logged.contains(&125));
        assert!(logged.contains(&1250) && !logged.contains(&1100) && logged.contains(&6000));
        assert_eq!(logged.len(), 100 + 36 + 16 + 25);
    }

    #[test]
    fn actor_stats_see_a_pinned_log_std_and_a_saturated_mean() {
        use burn::nn::{Initializer, LinearConfig};
        let dev = crate::device::host_device();
        let mut actor = crate::nets::GaussianActorConfig::new(3, 2).with_hidden(8).init(&dev);
        // Every log-std head output −50 (clamped to −20), every mean +50 before the tanh
        // (rounds to 1): every state is pinned and saturated in every dimension.
        let head = |c: f64| {
            LinearConfig::new(8, 2).with_initializer(Initializer::Constant { value: c }).init(&dev)
        };
        actor.log_std = head(-50.0);
        actor.mean = head(50.0);
        let probe = [0.1f32, -0.2, 0.3, 0.0, 0.5, -0.5];
        let s = gaussian_actor_stats(&actor, &probe, -20.0);
        let get = |k: &str| s.iter().find(|(n, _)| n == k).unwrap().1;
        for d in 0..2 {
            assert_eq!(get(&format!("log_std_pinned_{d}")), 1.0);
            assert_eq!(get(&format!("mu_saturated_{d}")), 2.0);
            assert_eq!(get(&format!("log_std_q50_{d}")), -20.0);
        }
    }

    #[test]
    fn rft_terms_add_up_to_the_actor_loss() {
        let s = rft_update_stats(0.5, 0.2, 0.1, -3.0);
        let get = |k: &str| s.iter().find(|(n, _)| n == k).unwrap().1;
        assert!((get("bc_term") - 0.01).abs() < 1e-15);
        assert!((get("q_term") + get("bc_term") - get("actor_loss")).abs() < 1e-15);
    }

    /// A resume from step 6 keeps the rows up to it (pretraining's at step 0 included), drops a
    /// killed attempt's later rows, and appends; a fresh start empties the file.
    #[test]
    fn the_log_resumes_at_its_checkpoint() {
        let dir = std::env::temp_dir().join(format!("dgn-diag-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("diag.csv");
        let mut log = DiagLog::open(&path, None).unwrap();
        log.rows("offline", 500, 0, &[("a".into(), 0.5)]).unwrap();
        log.rows("online", 0, 5, &[("a".into(), 1.0)]).unwrap();
        log.rows("online", 1, 6, &[("a".into(), 2.0)]).unwrap();
        log.rows("online", 2, 7, &[("a".into(), 3.0)]).unwrap();
        drop(log);
        let up_to_6 = |_: u64, step: u64| step <= 6;
        DiagLog::open(&path, Some(&up_to_6))
            .unwrap()
            .rows("online", 2, 7, &[("a".into(), 4.0)])
            .unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let rows =
            "offline,500,0,a,5.000000e-1\nonline,0,5,a,1.000000e0\nonline,1,6,a,2.000000e0\n";
        assert_eq!(text, format!("{HEADER}\n{rows}online,2,7,a,4.000000e0\n"));
        DiagLog::open(&path, None).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), format!("{HEADER}\n"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
