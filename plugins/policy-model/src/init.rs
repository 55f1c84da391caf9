//! Seeded weight initialisation. candle's own CPU random initialisers cannot be seeded, so
//! the VarMap is filled here (ChaCha, in `param_specs` order) before the network reads it.

use candle_core::{Device, Tensor, Var};
use candle_nn::VarMap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::network::{Init, ParamSpec};

/// Draw one parameter's initial values.
fn draw(spec: &ParamSpec, rng: &mut ChaCha8Rng) -> Vec<f32> {
    let n: usize = spec.shape.iter().product();
    match spec.init {
        Init::Const(v) => vec![v; n],
        Init::Uniform(b) => (0..n).map(|_| rng.gen_range(-b..b)).collect(),
    }
}

/// A VarMap holding freshly initialised variables for `specs`, reproducible from `seed`.
pub fn seeded_varmap(
    specs: &[ParamSpec],
    seed: u64,
    device: &Device,
) -> candle_core::Result<VarMap> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let map = VarMap::new();
    {
        let mut data = map
            .data()
            .lock()
            .map_err(|_| candle_core::Error::Msg("variable map lock poisoned".into()))?;
        for spec in specs {
            let t = Tensor::from_vec(draw(spec, &mut rng), spec.shape.as_slice(), device)?;
            data.insert(spec.name.clone(), Var::from_tensor(&t)?);
        }
    }
    Ok(map)
}
