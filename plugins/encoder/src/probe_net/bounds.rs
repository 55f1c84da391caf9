//! A bounded decoder (`bounded = true`): each output clamped to the range that output took
//! over the decoder's own training rows. Clamping to a box is a projection onto a convex set:
//! it leaves a point inside the box where it is and never moves a point farther from any
//! point of the box, so for every target inside the training targets' range the clamped
//! prediction is at least as close as the raw one (docs/research/language.md).

use candle_core::Tensor;
use serde::{Deserialize, Serialize};

use crate::error::EncoderError;

/// Per-output `[lo, hi]`, from the training targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Smallest training target of each output.
    pub lo: Vec<f32>,
    /// Largest training target of each output.
    pub hi: Vec<f32>,
}

impl Bounds {
    /// The range of each of the `width` columns of the row-major `y`.
    pub fn of_targets(y: &[f32], width: usize) -> Result<Self, EncoderError> {
        if width == 0 || y.is_empty() || !y.len().is_multiple_of(width) {
            return Err(EncoderError::Config(format!(
                "probe: bounded needs training targets ({} values for {width} outputs)",
                y.len()
            )));
        }
        let mut b = Self { lo: vec![f32::INFINITY; width], hi: vec![f32::NEG_INFINITY; width] };
        for row in y.chunks_exact(width) {
            for (j, &v) in row.iter().enumerate() {
                b.lo[j] = b.lo[j].min(v);
                b.hi[j] = b.hi[j].max(v);
            }
        }
        b.check(width).map_err(EncoderError::Config)?;
        Ok(b)
    }

    /// A saved box is usable for `width` outputs: one finite `lo <= hi` per output.
    pub fn check(&self, width: usize) -> Result<(), String> {
        let ok = self.lo.len() == width
            && self.hi.len() == width
            && self.lo.iter().zip(&self.hi).all(|(l, h)| l.is_finite() && h.is_finite() && l <= h);
        if ok {
            Ok(())
        } else {
            Err(format!(
                "bounds {:?}..{:?} are not one finite lo <= hi for each of {width} outputs",
                self.lo, self.hi
            ))
        }
    }

    /// Clamp the row-major `v` in place.
    pub fn clamp_rows(&self, v: &mut [f32]) {
        let width = self.lo.len().max(1);
        for row in v.chunks_exact_mut(width) {
            for ((x, l), h) in row.iter_mut().zip(&self.lo).zip(&self.hi) {
                *x = x.clamp(*l, *h);
            }
        }
    }

    /// Clamp the rows of `t` `[n, width]` (on `t`'s device).
    pub fn clamp_tensor(&self, t: &Tensor) -> Result<Tensor, EncoderError> {
        let lo = Tensor::from_slice(&self.lo, (1, self.lo.len()), t.device())?;
        let hi = Tensor::from_slice(&self.hi, (1, self.hi.len()), t.device())?;
        Ok(t.broadcast_maximum(&lo)?.broadcast_minimum(&hi)?)
    }
}

#[cfg(test)]
mod tests {
    use candle_core::Device;

    use super::*;

    fn unit_box() -> Bounds {
        Bounds::of_targets(&[-1.0, 0.0, 1.0, 1.0, 0.0, -1.0], 2).unwrap()
    }

    #[test]
    fn the_box_is_the_range_of_each_output() {
        assert_eq!(unit_box(), Bounds { lo: vec![-1.0, -1.0], hi: vec![1.0, 1.0] });
        assert!(Bounds::of_targets(&[], 2).is_err());
        assert!(Bounds::of_targets(&[1.0, 2.0, 3.0], 2).is_err());
        assert!(Bounds::of_targets(&[f32::NAN, 1.0], 2).is_err());
    }

    #[test]
    fn clamping_moves_only_what_is_outside_and_never_away_from_the_box() {
        let b = unit_box();
        let mut v = vec![2.18, 0.3, -0.5, -3.0, 0.2, 0.4];
        b.clamp_rows(&mut v);
        assert_eq!(v, vec![1.0, 0.3, -0.5, -1.0, 0.2, 0.4]);
        // Non-expansive towards any target inside the box.
        let raw = [2.18f32, 0.3];
        let mut c = raw;
        b.clamp_rows(&mut c);
        for target in [[1.0f32, 0.0], [0.0, 0.0], [-1.0, 1.0], [0.9, 0.3]] {
            let d = |p: [f32; 2]| ((p[0] - target[0]).powi(2) + (p[1] - target[1]).powi(2)).sqrt();
            assert!(d(c) <= d(raw), "{target:?}");
        }
    }

    #[test]
    fn the_tensor_clamp_equals_the_row_clamp() {
        let b = unit_box();
        let dev = Device::Cpu;
        let v = vec![2.18f32, 0.3, -0.5, -3.0, 1.5, -1.5];
        let t = Tensor::from_slice(&v, (3, 2), &dev).unwrap();
        let got = b.clamp_tensor(&t).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let mut want = v;
        b.clamp_rows(&mut want);
        assert_eq!(got, want);
    }

    #[test]
    fn a_damaged_saved_box_is_refused() {
        let b = Bounds { lo: vec![1.0, 0.0], hi: vec![0.0, 1.0] };
        assert!(b.check(2).unwrap_err().contains("lo <= hi"));
        assert!(unit_box().check(3).is_err());
    }
}
