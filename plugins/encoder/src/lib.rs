//! murmur's sentence-encoder plugin `bert`: any local BERT-family sentence-transformers model
//! directory (all-MiniLM-L6-v2 by default; GTE, BGE, E5 have the same layout), run with
//! candle and tokenizers, plus the latent-space probe (a small decoder from task vectors to
//! goals) trained with candle too, so the host links neither.

pub mod attention;
pub mod bert;
pub mod bert_config;
pub mod config;
pub mod error;
pub mod files;
pub mod gelu;
pub mod initials;
pub mod joint;
pub mod layered;
pub mod model_id;
pub mod pooling;
pub mod probe_net;
pub mod sense;
pub mod stems;
pub mod threads;
pub mod tune;
pub mod typos;

pub use bert::BertSentenceEncoder;
pub use probe_net::MlpProbe;

murmur_policy_api::export_encoder!(
    BertSentenceEncoder,
    probe = MlpProbe,
    name = "bert",
    description = "BERT-family sentence-transformers encoder (candle), with the goal probe"
);
