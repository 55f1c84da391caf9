//! End-to-end tests of murmur-bridge over real DDS and real Zenoh, against independent peers
//! (Python cyclonedds, Python eclipse-zenoh, zenohd). Every test opens DDS, so the whole binary
//! must run inside a private network namespace:
//!
//!     cargo build -p murmur-bridge --tests        # outside (needs the registry)
//!     scripts/netns-run cargo test -p murmur-bridge --offline
//!
//! Each test uses its own DDS domain and its own 127.0.0.1 port, so they run in parallel.
#![allow(clippy::unwrap_used)] // test code: a panic is the failure report

mod bench_smoke;
mod common;
mod interop;
mod router;
mod safety;
mod secure;
mod tls;
