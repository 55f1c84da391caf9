//! The factored graph layer (per-agent products, fused kernels) equals the literal
//! concatenation form, forward and backward.

mod common;

use candle_core::{Tensor, Var};
use common::{literal_pair, literal_q, max_diff, random, small_config, tensor};
use murmur_policy_model::fused::{self, PairDims};
use murmur_policy_model::network::GraphQ;
use murmur_policy_model::{composed, GraphQModel};

const B: usize = 3;
const N: usize = 4;

#[test]
fn pair_layer_equals_literal_concatenation() {
    let cfg = small_config("leaky_slope = 0.1");
    let model = GraphQModel::new(cfg.clone()).expect("model");
    let net = model.online();
    let obs = random(B * N * 4, 1.5, 1);
    let tasks = random(B * N * 6, 1.0, 2);
    let (o, z) = (tensor(&obs, B * N), tensor(&tasks, B * N));
    let p = (net.obs_products(&o).expect("o") + net.task_products(&z).expect("z"))
        .expect("p")
        .reshape((B, N, 2, 32))
        .expect("reshape");
    let params = Tensor::stack(&[&net.pair_bias, &net.pair_norm_weight, &net.pair_norm_bias], 1)
        .expect("stack");
    let fused_out = fused::pair(&p, &params, net.act).expect("fused");
    let composed_out = composed::pair(&p, &params, net.act).expect("composed");
    for e in 0..2 {
        let lit = literal_pair(net, e, &o, &z, B, N);
        let d = max_diff(&fused_out.get(e).expect("e"), &lit);
        assert!(d < 1e-5, "member {e}: fused differs from literal by {d}");
        let d = max_diff(&composed_out.get(e).expect("e"), &lit);
        assert!(d < 1e-5, "member {e}: composed differs from literal by {d}");
    }
}

#[test]
fn whole_network_equals_literal_form() {
    let mut model = GraphQModel::new(small_config("seed = 7")).expect("model");
    let obs = random(B * N * 4, 1.5, 3);
    let tasks = random(B * N * 6, 1.0, 4);
    let q = model.q_all(&obs, &tasks, B, N).expect("q");
    let (o, z) = (tensor(&obs, B * N), tensor(&tasks, B * N));
    for e in 0..2 {
        let d = max_diff(&q.get(e).expect("e"), &literal_q(model.online(), e, &o, &z, B, N));
        assert!(d < 1e-5, "member {e}: Q differs from literal form by {d}");
    }
}

/// Gradients through the fused kernels equal autograd through the literal form.
#[test]
fn gradients_equal_literal_form() {
    let model = GraphQModel::new(small_config("seed = 3\nleaky_slope = 0.2")).expect("model");
    let src = model.online();
    // Fresh variables holding the same values, so both forms are differentiated w.r.t. them.
    let var = |t: &Tensor| Var::from_tensor(&t.copy().expect("copy")).expect("var");
    let vars: Vec<Var> =
        [&src.pair_obs, &src.pair_task, &src.pair_bias, &src.pair_norm_weight, &src.pair_norm_bias]
            .into_iter()
            .chain(
                src.blocks.iter().flat_map(|b| [&b.weight, &b.bias, &b.norm_weight, &b.norm_bias]),
            )
            .chain([&src.head_weight, &src.head_bias])
            .map(var)
            .collect();
    let mut net: GraphQ = src.clone();
    let t = |i: usize| vars[i].as_tensor().clone();
    (net.pair_obs, net.pair_task, net.pair_bias, net.pair_norm_weight, net.pair_norm_bias) =
        (t(0), t(1), t(2), t(3), t(4));
    for (k, b) in net.blocks.iter_mut().enumerate() {
        (b.weight, b.bias, b.norm_weight, b.norm_bias) =
            (t(5 + 4 * k), t(6 + 4 * k), t(7 + 4 * k), t(8 + 4 * k));
    }
    (net.head_weight, net.head_bias) = (t(13), t(14));

    let obs = random(B * N * 4, 1.5, 5);
    let tasks = random(B * N * 6, 1.0, 6);
    let (o, z) = (tensor(&obs, B * N), tensor(&tasks, B * N));
    let w = tensor(&random(2 * B * N * 5, 1.0, 7), 2 * B * N).reshape((2, B * N, 5)).expect("w");
    let fused_loss = (net.forward(&o, &net.task_products(&z).expect("z"), B, N).expect("fwd") * &w)
        .expect("mul")
        .sum_all()
        .expect("sum");
    let lit =
        Tensor::stack(&[literal_q(&net, 0, &o, &z, B, N), literal_q(&net, 1, &o, &z, B, N)], 0)
            .expect("stack");
    let lit_loss = (lit * &w).expect("mul").sum_all().expect("sum");
    let (gf, gl) = (fused_loss.backward().expect("bwd"), lit_loss.backward().expect("bwd"));
    for (i, v) in vars.iter().enumerate() {
        let (a, b) = (
            gf.get(v.as_tensor()).expect("fused grad"),
            gl.get(v.as_tensor()).expect("literal grad"),
        );
        let scale = b
            .abs()
            .expect("abs")
            .flatten_all()
            .expect("f")
            .max(0)
            .expect("m")
            .to_scalar::<f32>()
            .expect("s");
        let d = max_diff(a, b);
        assert!(
            d <= 1e-4 * scale.max(1.0),
            "parameter {i}: gradient differs by {d} (scale {scale})"
        );
    }
}

/// The slice kernels directly: rows of the output depend only on their own batch row.
#[test]
fn pair_kernel_rows_are_independent() {
    let d = PairDims { batch: 2, agents: 3, ensemble: 1, hidden: 8 };
    let params: Vec<f32> = [vec![0.1; 8], vec![1.0; 8], vec![0.0; 8]].concat();
    let act = fused::Act { slope: 0.01, eps: 1e-5 };
    let mut p = random(2 * 3 * 16, 1.0, 9);
    let mut a = vec![0.0; 2 * 3 * 8];
    fused::pair_forward(&p, d, &params, act, &mut a);
    for v in &mut p[48..] {
        *v += 1.0;
    }
    let mut b = vec![0.0; 2 * 3 * 8];
    fused::pair_forward(&p, d, &params, act, &mut b);
    assert_eq!(a[..24], b[..24], "batch row 0 must not see row 1");
    assert_ne!(a[24..], b[24..]);
}
