//! Which learner a run trains with on its device.

use std::path::Path;

use crate::checkpoint::{self};
use crate::config::{Algo, TrainConfig};
use crate::learner::Learner;

use super::observer::Observer;
use super::run::ckpt;
use crate::error::TrainError;

/// The Adam files of the fused learners in a checkpoint (TD3's actor and critic, IQL's Q and V).
pub(super) const FUSED_ADAM_FILES: [&str; 4] =
    ["critic_adam.bin", "actor_adam.bin", "iql_q_adam.bin", "iql_v_adam.bin"];

/// The config a run trains with on `cfg.device`. The fused learners are hand-written CPU code
/// over host buffers, so on a GPU burn's learner stands in (`td3.learner`, or `iql.learner` for
/// IQL, becomes `"burn"`), with a note to the observer. The run's `config.toml` records the
/// learner that trained, so the run resumes with it on the CPU too. A checkpoint of a fused
/// learner holds its Adam state in the fused learner's own layout, which burn's cannot read: on
/// a GPU it is refused with an error that says to resume on the CPU. BC (`algo = "bc"`, and
/// IBRL's BC pretraining) trains on the CPU whatever the device.
pub(super) fn on_device(
    cfg: &TrainConfig,
    resume: bool,
    out: &Path,
    observer: &mut dyn Observer,
) -> Result<TrainConfig, TrainError> {
    let mut cfg = cfg.clone();
    if !cfg.device.is_gpu() {
        return Ok(cfg);
    }
    if cfg.algo == Algo::Bc {
        observer.note(&format!(
            "algo = \"bc\" trains on the CPU (--device {} is not used)",
            cfg.device
        ));
        return Ok(cfg);
    }
    let root = out.join("checkpoints");
    let latest = if resume { checkpoint::latest(&root).map_err(ckpt(&root))? } else { None };
    if let Some(checkpoint::Found { dir, .. }) = latest {
        if let Some(f) = FUSED_ADAM_FILES.iter().find(|f| dir.join(f).exists()) {
            let msg = format!(
                "{f}: this checkpoint was trained by a fused learner, which runs on the CPU only \
                 (its Adam state is in the fused learner's own layout, not burn's); resume it \
                 with --device cpu"
            );
            return Err(TrainError::Checkpoint { path: dir, msg });
        }
    }
    let (key, learner) = match cfg.algo {
        Algo::Iql => ("iql.learner", &mut cfg.iql.learner),
        _ => ("td3.learner", &mut cfg.td3.learner),
    };
    if *learner == Learner::Fused {
        *learner = Learner::Burn;
        observer.note(&format!(
            "--device {}: {key} = \"burn\" instead of \"fused\" (the fused learner is CPU code); \
             the run's config.toml records it",
            cfg.device
        ));
    }
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use std::fs;
    use std::path::PathBuf;

    use super::*;
    use crate::Compute;

    #[derive(Default)]
    struct Notes(Vec<String>);
    impl Observer for Notes {
        fn note(&mut self, msg: &str) {
            self.0.push(msg.to_string());
        }
    }

    fn scratch(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("dgn-core-on-device-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    /// On the CPU nothing changes; on a GPU burn's learner replaces the fused one (with a
    /// note), in the section the method trains with; BC stays as it is.
    #[test]
    fn a_gpu_run_trains_with_burns_learner() {
        let out = scratch("fresh");
        let cpu = TrainConfig::dgn();
        assert_eq!(on_device(&cpu, false, &out, &mut Notes::default()).unwrap(), cpu);
        let mut notes = Notes::default();
        let gpu =
            on_device(&cpu.clone().device(Compute::Cuda(0)), false, &out, &mut notes).unwrap();
        assert_eq!((gpu.td3.learner, gpu.iql.learner), (Learner::Burn, Learner::Fused));
        assert!(notes.0[0].contains("td3.learner = \"burn\""), "{:?}", notes.0);
        let iql = TrainConfig::iql().device(Compute::Cuda(1));
        let gpu = on_device(&iql, false, &out, &mut Notes::default()).unwrap();
        assert_eq!((gpu.td3.learner, gpu.iql.learner), (Learner::Fused, Learner::Burn));
        let mut notes = Notes::default();
        let bc = TrainConfig::bc().device(Compute::Cuda(0));
        assert_eq!(on_device(&bc, false, &out, &mut notes).unwrap(), bc);
        assert!(notes.0[0].contains("trains on the CPU"), "{:?}", notes.0);
    }

    /// A fused learner's checkpoint resumes on the CPU only; burn's resumes anywhere.
    #[test]
    fn a_fused_checkpoint_is_refused_on_a_gpu_before_anything_is_written() {
        let out = scratch("resume");
        let dir = out.join("checkpoints/step-000000100");
        fs::create_dir_all(&dir).unwrap();
        fs::write(out.join("checkpoints/LATEST"), "step-000000100").unwrap();
        fs::write(dir.join("critic_optim.bpk"), "").unwrap();
        let gpu = TrainConfig::rlpd().device(Compute::Cuda(0));
        let burn = on_device(&gpu, true, &out, &mut Notes::default()).unwrap();
        assert_eq!(burn.td3.learner, Learner::Burn);
        fs::write(dir.join("critic_adam.bin"), "").unwrap();
        let e = on_device(&gpu, true, &out, &mut Notes::default()).unwrap_err().to_string();
        assert!(e.contains("critic_adam.bin") && e.contains("resume it with --device cpu"), "{e}");
        let cpu = on_device(&TrainConfig::rlpd(), true, &out, &mut Notes::default()).unwrap();
        assert_eq!(cpu.td3.learner, Learner::Fused);
        fs::remove_dir_all(&out).unwrap();
    }
}
