//! GELU (the exact, erf form BERT uses) on plain arrays with a rational approximation of erf
//! that the compiler vectorises. candle's `gelu_erf` calls libm's scalar `erf` per element:
//! measured here, 0.8 ms of a one-sentence MiniLM pass (110 K activations), against 0.12 ms
//! for this. Used for inference only; training keeps candle's op, which has a gradient.

use candle_core::Tensor;

/// `erf(x)` for f32: `x * P(x^2) / Q(x^2)` on `[-4, 4]` (beyond it erf is +-1 in f32), the
/// rational approximation Eigen uses for its vectorised erf. Tested within 5e-7 of f64 erf.
fn erf(a: f32) -> f32 {
    let x = a.clamp(-4.0, 4.0);
    let x2 = x * x;
    let mut p = x2 * -2.726_142_3e-10 + 2.770_681_4e-8;
    p = x2 * p - 2.101_024e-6;
    p = x2 * p - 5.692_506_4e-5;
    p = x2 * p - 7.349_906_3e-4;
    p = x2 * p - 2.954_6e-3;
    p = x2 * p - 1.609_603_3e-2;
    let mut q = x2 * -1.456_607_2e-5 - 2.133_740_6e-4;
    q = x2 * q - 1.682_827e-3;
    q = x2 * q - 7.373_329e-3;
    q = x2 * q - 1.426_474e-2;
    x * p / q
}

/// `0.5 x (1 + erf(x / sqrt 2))` elementwise, in place.
fn gelu_in_place(v: &mut [f32]) {
    for x in v.iter_mut() {
        *x = 0.5 * *x * (1.0 + erf(*x * std::f32::consts::FRAC_1_SQRT_2));
    }
}

/// GELU of an f32 tensor (any shape), without a gradient.
pub fn gelu_erf(t: &Tensor) -> candle_core::Result<Tensor> {
    let mut v: Vec<f32> = t.flatten_all()?.to_vec1()?;
    gelu_in_place(&mut v);
    Tensor::from_vec(v, t.shape(), t.device())
}

#[cfg(test)]
mod tests {
    use candle_core::Device;

    use super::*;

    #[test]
    fn erf_is_within_5e7_of_the_exact_value() {
        let mut worst = 0f64;
        for i in -80_000..=80_000 {
            let x = i as f64 / 10_000.0;
            // candle's f64 erf (libm's).
            let exact = candle_core::cpu::erf::erf_f64(x);
            worst = worst.max((f64::from(erf(x as f32)) - exact).abs());
        }
        assert!(worst < 5e-7, "{worst}");
    }

    #[test]
    fn gelu_equals_candles_and_keeps_the_shape() {
        let dev = Device::Cpu;
        let t = (Tensor::arange(-4000f32, 4000.0, &dev).unwrap() / 500.0)
            .unwrap()
            .reshape((2, 4, 1000))
            .unwrap();
        let want = t.gelu_erf().unwrap();
        let got = gelu_erf(&t).unwrap();
        assert_eq!(got.dims(), want.dims());
        let diff = (got - want).unwrap().abs().unwrap();
        let worst = diff.max_all().unwrap().to_scalar::<f32>().unwrap();
        assert!(worst < 2e-6, "{worst}");
    }
}
