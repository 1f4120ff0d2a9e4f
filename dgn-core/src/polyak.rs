//! Soft target updates `θ̄ ← (1 − τ) θ̄ + τ θ` (`ibrl_utils.py:55-57`). burn has none built in:
//! one visitor collects the online parameters in traversal order, one mapper blends them into the
//! target, which has the same structure.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Tensor;

struct Collect(Vec<Tensor<1>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let n = t.shape().num_elements();
        self.0.push(t.reshape([n]));
    }
}

struct Blend {
    src: std::vec::IntoIter<Tensor<1>>,
    tau: f64,
}

impl ModuleMapper for Blend {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let src = self.src.next().expect("target and online modules differ in structure");
        let tau = self.tau;
        param.map(|t| {
            let dims = t.dims();
            t.mul_scalar(1.0 - tau) + src.reshape(dims).mul_scalar(tau)
        })
    }
}

/// Returns `target` moved a fraction `tau` toward `online`. `online` may live on an autodiff
/// device: its values are taken detached ([`Module::valid`]), on `target`'s plain device.
pub fn soft_update<M: Module>(target: M, online: &M, tau: f64) -> M {
    let mut collect = Collect(Vec::new());
    online.valid().visit(&mut collect);
    let n = collect.0.len();
    let mut blend = Blend { src: collect.0.into_iter(), tau };
    let out = target.map(&mut blend);
    assert_eq!(blend.src.len(), 0, "target has fewer parameters than online ({n})");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::ActorConfig;
    use burn::tensor::Device;

    fn flat(m: &impl Module) -> Vec<f32> {
        let mut c = Collect(Vec::new());
        m.visit(&mut c);
        c.0.into_iter().flat_map(|t| t.into_data().try_into_vec::<f32>().unwrap()).collect()
    }

    #[test]
    fn blends_every_parameter_by_tau() {
        let dev = Device::flex();
        dev.seed(1);
        let cfg = ActorConfig::new(3, 2).with_hidden(4);
        let online = cfg.init(&dev.clone().autodiff());
        let target = cfg.init(&dev);
        let (o, t) = (flat(&online.valid()), flat(&target));
        let blended = flat(&soft_update(target, &online, 0.01));
        assert_eq!(blended.len(), o.len());
        for ((b, o), t) in blended.iter().zip(&o).zip(&t) {
            assert!((b - (0.99 * t + 0.01 * o)).abs() < 1e-6);
        }
    }
}
