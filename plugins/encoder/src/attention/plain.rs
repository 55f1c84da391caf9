//! The pool's inference for a few sentences on plain arrays. After the scorer (two matmuls,
//! left to candle), pooling a sentence is ~25 small candle ops (softmax under the mask, the
//! mean share, a weighted sum and a normalisation per layer, the mix), each with a fixed
//! cost (allocation, dispatch: several microseconds) far above its arithmetic for one
//! sentence. These loops give the same vectors (tested against candle to 1e-6).

/// Token weights `[b, s]` from scores `[b, s]` under `mask` (1 = token): a softmax over each
/// sentence's tokens, padding at zero, `mean_share` of mean pooling mixed in.
pub(crate) fn token_weights(scores: &[f32], mask: &[u32], s: usize, mean_share: f32) -> Vec<f32> {
    let mut out = Vec::with_capacity(scores.len());
    for (sc, m) in scores.chunks_exact(s.max(1)).zip(mask.chunks_exact(s.max(1))) {
        let kept = |i: usize| m[i] != 0;
        let max = (0..sc.len()).filter(|&i| kept(i)).map(|i| sc[i]).fold(f32::MIN, f32::max);
        let e: Vec<f32> =
            (0..sc.len()).map(|i| if kept(i) { (sc[i] - max).exp() } else { 0.0 }).collect();
        let total = e.iter().sum::<f32>().max(f32::MIN_POSITIVE);
        let tokens = m.iter().filter(|&&v| v != 0).count().max(1) as f32;
        out.extend((0..sc.len()).map(|i| {
            // With a share of 0 this is exactly the softmax (0 * m = 0, p * 1 = p).
            let mean = if kept(i) { 1.0 / tokens } else { 0.0 };
            mean * mean_share + e[i] / total * (1.0 - mean_share)
        }));
    }
    out
}

/// A gated pool's token weights: each kept token's own sigmoid, padding at zero.
pub(crate) fn gate_weights(scores: &[f32], mask: &[u32]) -> Vec<f32> {
    scores
        .iter()
        .zip(mask)
        .map(|(&x, &m)| if m != 0 { 1.0 / (1.0 + (-x).exp()) } else { 0.0 })
        .collect()
}

/// Weighted sums `[b, h]` of states `[b, s, h]` with token weights `[b, s]`.
pub(crate) fn weighted_sum(states: &[f32], weights: &[f32], s: usize) -> Vec<f32> {
    let rows = weights.len() / s.max(1);
    let h = states.len() / weights.len().max(1);
    let mut out = vec![0f32; rows * h];
    for (b, acc) in out.chunks_exact_mut(h.max(1)).enumerate() {
        for t in 0..s {
            let w = weights[b * s + t];
            let token = &states[(b * s + t) * h..(b * s + t + 1) * h];
            acc.iter_mut().zip(token).for_each(|(a, x)| *a += w * x);
        }
    }
    out
}

/// Each `width`-wide row scaled to unit length (rows of zeros stay zero).
pub(crate) fn normalize_rows(x: &mut [f32], width: usize) {
    for row in x.chunks_exact_mut(width.max(1)) {
        let norm = row.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-12);
        row.iter_mut().for_each(|v| *v /= norm);
    }
}

/// Per sentence, the layers' rows side by side: `[b, layers * h]`.
pub(crate) fn concat_rows(layers: &[Vec<f32>], b: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(layers.iter().map(Vec::len).sum());
    for r in 0..b {
        for l in layers {
            let h = l.len() / b.max(1);
            out.extend_from_slice(&l[r * h..(r + 1) * h]);
        }
    }
    out
}

/// The layers' rows averaged element by element.
pub(crate) fn mean_rows(layers: &[Vec<f32>]) -> Vec<f32> {
    let n = layers.len().max(1) as f32;
    let mut out = layers.first().cloned().unwrap_or_default();
    for l in layers.iter().skip(1) {
        out.iter_mut().zip(l).for_each(|(a, x)| *a += x);
    }
    out.iter_mut().for_each(|v| *v /= n);
    out
}

/// Mask `[b * len]` of the sequences `ids` padded to `len`: 1 where a token's id is in
/// `seen` (sorted), 0 for an unseen token and for padding. With `pieces` (`pieces[id]`: the
/// token continues a word, "##…"), a piece also counts as unseen when the token that starts
/// its word is unseen: a piece means something only as part of a word the pool knows the
/// start of (`whole_words`). (Both paths use it, not only the few-sentence one.)
pub(crate) fn seen_mask(
    ids: &[&Vec<u32>],
    len: usize,
    seen: &[u32],
    pieces: Option<&[bool]>,
) -> Vec<u32> {
    let known = |id: &u32| seen.binary_search(id).is_ok();
    let piece = |id: &u32| pieces.is_some_and(|p| p.get(*id as usize).copied().unwrap_or(false));
    ids.iter()
        .flat_map(|seq| {
            let mut head = true;
            (0..len).map(move |i| {
                seq.get(i).map_or(0, |id| {
                    let own = known(id);
                    if piece(id) {
                        u32::from(own && head)
                    } else {
                        head = own;
                        u32::from(own)
                    }
                })
            })
        })
        .collect()
}

/// Per sentence, the share of `weights` `[b * len]` that falls where `seen` `[b * len]` (a
/// [`seen_mask`]) is 0: the pooling weight unseen tokens carry (padding has no weight).
pub(crate) fn unseen_shares(weights: &[f32], seen: &[u32], len: usize) -> Vec<f32> {
    weights
        .chunks(len.max(1))
        .zip(seen.chunks(len.max(1)))
        .map(|(w, k)| {
            // Folds from +0.0: an empty float sum is -0.0, which prints as "-0 %".
            let total = w.iter().fold(0.0f32, |a, w| a + w);
            let unseen = w.iter().zip(k).filter(|(_, &k)| k == 0).fold(0.0f32, |a, (w, _)| a + w);
            if total > 0.0 {
                unseen / total
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use candle_core::{Device, Tensor};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::attention::{AttentionPool, PoolConfig};
    use crate::pooling::l2_normalize;

    fn worst(a: &[f32], b: &Tensor) -> f32 {
        let b = b.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert_eq!(a.len(), b.len());
        a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max)
    }

    #[test]
    fn weights_sums_and_norms_equal_candles() {
        let dev = Device::Cpu;
        let pool_with = |share: f64| {
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let mut pool = AttentionPool::init(6, 4, &mut rng, &dev).unwrap();
            // A score layer that is not zero, so the learned weights are not uniform.
            let w = Tensor::new(&[[2f32, -1.5, 0.7, 3.0]], &dev).unwrap();
            pool.score.set(&w, &Tensor::new(&[0.3f32], &dev).unwrap()).unwrap();
            pool.configured(&PoolConfig { mean_share: share, ..Default::default() })
        };
        let states = Tensor::randn(0f32, 1.0, (3, 5, 6), &dev).unwrap();
        let mask =
            Tensor::new(&[[1u32, 1, 1, 0, 0], [1, 1, 1, 1, 1], [1, 0, 0, 0, 0]], &dev).unwrap();
        let scores = pool_with(0.0).scores(&states).unwrap();
        let scores: Vec<f32> = scores.flatten_all().unwrap().to_vec1().unwrap();
        let keep: Vec<u32> = mask.flatten_all().unwrap().to_vec1().unwrap();
        let flat: Vec<f32> = states.flatten_all().unwrap().to_vec1().unwrap();
        for share in [0.0, 0.5, 0.9] {
            let pool = pool_with(share);
            let want = pool.weights(&states, &mask).unwrap();
            let got = token_weights(&scores, &keep, 5, share as f32);
            assert!(worst(&got, &want) < 1e-6, "share {share}");
            assert_eq!(&got[5 * 2 + 1..], &[0.0; 4], "padding has no weight");
            let summed = crate::attention::weighted_sum(&states, &want).unwrap();
            let mine = weighted_sum(&flat, &got, 5);
            assert!(worst(&mine, &summed) < 1e-5, "share {share}");
            let mut normed = mine.clone();
            normalize_rows(&mut normed, 6);
            assert!(worst(&normed, &l2_normalize(&summed).unwrap()) < 1e-6, "share {share}");
        }
    }

    #[test]
    fn gate_weights_equal_candles() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut pool = AttentionPool::init(6, 4, &mut rng, &dev).unwrap();
        let w = Tensor::new(&[[2f32, -1.5, 0.7, 3.0]], &dev).unwrap();
        pool.score.set(&w, &Tensor::new(&[-0.2f32], &dev).unwrap()).unwrap();
        let pool = pool.configured(&PoolConfig { gate: true, ..Default::default() });
        let states = Tensor::randn(0f32, 1.0, (2, 4, 6), &dev).unwrap();
        let mask = Tensor::new(&[[1u32, 1, 0, 0], [1, 1, 1, 1]], &dev).unwrap();
        let scores: Vec<f32> =
            pool.scores(&states).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        let keep: Vec<u32> = mask.flatten_all().unwrap().to_vec1().unwrap();
        let got = gate_weights(&scores, &keep);
        assert!(worst(&got, &pool.weights(&states, &mask).unwrap()) < 1e-6);
        assert_eq!(&got[2..4], &[0.0, 0.0], "padding has no weight");
    }

    #[test]
    fn layers_concatenate_per_sentence_and_average() {
        let a = vec![1f32, 2.0, 3.0, 4.0];
        let b = vec![10f32, 20.0, 30.0, 40.0];
        assert_eq!(
            concat_rows(&[a.clone(), b.clone()], 2),
            [1.0, 2.0, 10.0, 20.0, 3.0, 4.0, 30.0, 40.0]
        );
        assert_eq!(mean_rows(&[a, b]), [5.5, 11.0, 16.5, 22.0]);
        let mut zero = vec![0f32; 3];
        normalize_rows(&mut zero, 3);
        assert_eq!(zero, [0.0; 3]);
    }

    #[test]
    fn the_unseen_share_is_the_weight_on_unseen_tokens_over_all_weight() {
        // Two sentences of 3 slots: the second's last slot is padding.
        let w = [0.5, 0.25, 0.25, 0.6, 0.2, 0.0];
        let seen = [1, 0, 1, 0, 1, 0];
        let shares = unseen_shares(&w, &seen, 3);
        assert!((shares[0] - 0.25).abs() < 1e-6 && (shares[1] - 0.75).abs() < 1e-6, "{shares:?}");
        assert_eq!(unseen_shares(&[0.0, 0.0], &[0, 0], 2), [0.0]);
        assert!(unseen_shares(&[0.5, 0.5], &[1, 1], 2)[0].is_sign_positive(), "0, not -0");
    }

    #[test]
    fn the_seen_mask_keeps_seen_ids_and_drops_unseen_ones_and_padding() {
        let (a, b) = (vec![101u32, 7, 9, 102], vec![101u32, 8, 102]);
        let seen = [7u32, 9, 101, 102];
        assert_eq!(seen_mask(&[&a, &b], 4, &seen, None), [1, 1, 1, 1, 1, 0, 1, 0]);
    }

    #[test]
    fn with_pieces_a_seen_piece_of_a_word_whose_start_is_unseen_is_unseen() {
        // 5 and 6 are pieces ("##r", "##lowe"); 7 and 5 are seen, 8 is not.
        let mut pieces = vec![false; 10];
        pieces[5] = true;
        pieces[6] = true;
        let seen = [5u32, 7, 101, 102];
        // [CLS] ct ##r [SEP]: "ct" unseen, so its "##r" too.
        let ctr = vec![101u32, 8, 5, 102];
        // [CLS] left ##lowe ##r [SEP]: "left" seen, its unseen piece stays unseen, "##r" seen.
        let lower = vec![101u32, 7, 6, 5, 102];
        assert_eq!(seen_mask(&[&ctr], 4, &seen, None), [1, 0, 1, 1]);
        assert_eq!(seen_mask(&[&ctr], 4, &seen, Some(&pieces)), [1, 0, 0, 1]);
        assert_eq!(seen_mask(&[&lower], 5, &seen, Some(&pieces)), [1, 1, 0, 1, 1]);
        // A new word restarts: an unseen word does not reach the next word's pieces.
        let two = vec![101u32, 8, 7, 5, 102];
        assert_eq!(seen_mask(&[&two], 5, &seen, Some(&pieces)), [1, 0, 1, 1, 1]);
    }
}
