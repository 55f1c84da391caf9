//! Dot product of 16-bit (IEEE half) weights with a 32-bit vector: the plain decoder's
//! kernel. A new sentence's decode is bound by reading the ensemble's weights (the encoder
//! has just streamed ~90 MB through the caches), so halving their bytes halves its cost;
//! half's 11-bit mantissa keeps each weight to 5e-4 relative. The x86 path converts and
//! multiplies 16 weights per step with F16C and FMA; elsewhere the weights are widened in
//! small chunks and summed by the portable loop, to the same value up to summation order.

use half::f16;
use half::slice::HalfFloatSliceExt;

/// Weights widened per portable step (on the stack).
const CHUNK: usize = 64;

/// A dot-product kernel: `sum(w[i] * x[i])` over the shorter of the two.
pub(crate) type Dot = fn(&[f16], &[f32]) -> f32;

/// The fastest kernel this CPU runs, chosen once (a decoder holds it, so the ~3800 dot
/// products of a sentence do not each ask the CPU).
pub(crate) fn kernel() -> Dot {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("f16c")
        {
            return x86_checked;
        }
    }
    portable_dot
}

/// The x86 kernel; only [`kernel`] hands it out, after detecting the features.
#[cfg(target_arch = "x86_64")]
fn x86_checked(w: &[f16], x: &[f32]) -> f32 {
    let n = w.len().min(x.len());
    // SAFETY: `kernel` returns this function only on a CPU with AVX2, FMA and F16C (the
    // features `x86::dot` is compiled for), and both slices are cut to the same length.
    unsafe { x86::dot(&w[..n], &x[..n]) }
}

/// The portable kernel.
fn portable_dot(w: &[f16], x: &[f32]) -> f32 {
    let n = w.len().min(x.len());
    portable(&w[..n], &x[..n])
}

/// Widen a chunk at a time, then eight independent sums (so the compiler vectorises).
fn portable(w: &[f16], x: &[f32]) -> f32 {
    let mut wide = [0f32; CHUNK];
    let mut acc = [0f32; 8];
    let mut tail = 0f32;
    for (wc, xc) in w.chunks(CHUNK).zip(x.chunks(CHUNK)) {
        let wide = &mut wide[..wc.len()];
        wc.convert_to_f32_slice(wide);
        let (a, b) = (wide.chunks_exact(8), xc.chunks_exact(8));
        tail += a.remainder().iter().zip(b.remainder()).map(|(p, q)| p * q).sum::<f32>();
        for (p, q) in a.zip(b) {
            for i in 0..8 {
                acc[i] += p[i] * q[i];
            }
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use half::f16;

    /// # Safety
    /// The CPU must support AVX2, FMA and F16C, and `w.len() == x.len()`.
    #[target_feature(enable = "avx2,fma,f16c")]
    pub(super) unsafe fn dot(w: &[f16], x: &[f32]) -> f32 {
        let steps = w.len() / 16;
        let (pw, px) = (w.as_ptr(), x.as_ptr());
        let (mut a0, mut a1) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        for s in 0..steps {
            let i = s * 16;
            // SAFETY: i + 16 <= len for both slices; f16 is a transparent u16, so eight of
            // them are one unaligned 128-bit load.
            unsafe {
                let w0 = _mm256_cvtph_ps(_mm_loadu_si128(pw.add(i).cast()));
                let w1 = _mm256_cvtph_ps(_mm_loadu_si128(pw.add(i + 8).cast()));
                a0 = _mm256_fmadd_ps(w0, _mm256_loadu_ps(px.add(i)), a0);
                a1 = _mm256_fmadd_ps(w1, _mm256_loadu_ps(px.add(i + 8)), a1);
            }
        }
        let mut lanes = [0f32; 8];
        // SAFETY: `lanes` holds eight floats.
        unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), _mm256_add_ps(a0, a1)) };
        let done = steps * 16;
        let tail: f32 = w[done..].iter().zip(&x[done..]).map(|(p, q)| p.to_f32() * q).sum();
        lanes.iter().sum::<f32>() + tail
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize) -> (Vec<f16>, Vec<f32>) {
        let w = (0..n).map(|i| f16::from_f32(((i * 7 % 23) as f32 - 11.0) * 0.01)).collect();
        let x = (0..n).map(|i| ((i * 13 % 17) as f32 - 8.0) * 0.1).collect();
        (w, x)
    }

    /// The same sum in f64, term by term.
    fn exact(w: &[f16], x: &[f32]) -> f64 {
        w.iter().zip(x).map(|(a, b)| f64::from(a.to_f32()) * f64::from(*b)).sum()
    }

    #[test]
    fn every_length_sums_every_term_on_both_paths() {
        // Tails below one step, one step, chunk boundaries, and the decoder's widths.
        for n in [0, 1, 7, 15, 16, 17, 63, 64, 65, 130, 256, 768] {
            let (w, x) = data(n);
            let want = exact(&w, &x);
            let chosen = kernel()(&w, &x);
            for (path, got) in [("chosen", chosen), ("portable", portable_dot(&w, &x))] {
                let err = (f64::from(got) - want).abs();
                assert!(err < 1e-4 * (1.0 + want.abs()), "{path}, {n} terms: {got} vs {want}");
            }
        }
    }

    #[test]
    fn the_shorter_slice_sets_the_length() {
        let (w, x) = data(40);
        for dot in [kernel(), portable_dot as Dot] {
            assert_eq!(dot(&w[..24], &x), dot(&w[..24], &x[..24]));
            assert_eq!(dot(&w, &x[..24]), dot(&w[..24], &x[..24]));
        }
    }
}
