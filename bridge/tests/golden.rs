//! Byte-exact CDR against payloads serialised by Cyclone DDS (Python cyclonedds 11.0.1), copied
//! from the shared interop vectors into `tests/data/freyja_golden.json`. No DDS is opened.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use murmur_bridge::msg::{from_payload, to_payload, CurrentState, Header, ReferenceState, Time};
use serde_json::Value;

fn golden() -> Value {
    serde_json::from_str(include_str!("data/freyja_golden.json")).expect("golden json parses")
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

fn header(v: &Value) -> Header {
    Header {
        stamp: Time {
            sec: v["stamp"]["sec"].as_i64().unwrap() as i32,
            nanosec: v["stamp"]["nanosec"].as_u64().unwrap() as u32,
        },
        frame_id: v["frame_id"].as_str().unwrap().to_string(),
    }
}

fn reference_from_json(v: &Value) -> ReferenceState {
    let f = |k: &str| v[k].as_f64().unwrap();
    ReferenceState {
        header: header(&v["header"]),
        pn: f("pn"),
        pe: f("pe"),
        pd: f("pd"),
        vn: f("vn"),
        ve: f("ve"),
        vd: f("vd"),
        yaw: f("yaw"),
        an: f("an"),
        ae: f("ae"),
        ad: f("ad"),
    }
}

fn current_from_json(v: &Value) -> CurrentState {
    let sv: Vec<f64> =
        v["state_vector"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    CurrentState {
        header: header(&v["header"]),
        state_vector: sv.try_into().unwrap(),
        state_valid: v["state_valid"].as_u64().unwrap() as u8,
    }
}

/// The golden value must serialise to exactly the golden bytes, and the bytes parse back to it.
fn byte_exact<T>(name: &str, value: impl Fn(&Value) -> T)
where
    T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let g = &golden()[name];
    assert_eq!(g["dds_type"], format!("freyja_msgs::msg::dds_::{name}_"));
    let msg = value(&g["value"]);
    let bytes = hex(g["hex"].as_str().unwrap());
    assert_eq!(to_payload(&msg).unwrap(), bytes, "{name}");
    assert_eq!(from_payload::<T>(&bytes).unwrap(), msg, "{name}");
}

#[test]
fn reference_state_is_byte_exact_with_cyclone() {
    byte_exact("ReferenceState", reference_from_json);
}

#[test]
fn current_state_is_byte_exact_with_cyclone() {
    byte_exact("CurrentState", current_from_json);
}

#[test]
fn trailing_padding_is_accepted() {
    for name in ["ReferenceState", "CurrentState"] {
        let g = &golden()[name];
        let mut bytes = hex(g["hex"].as_str().unwrap());
        // Some writers pad the body to a multiple of 4 (and say so in the options bytes).
        let pad = (4 - bytes.len() % 4) % 4 + 4;
        bytes.extend(std::iter::repeat_n(0u8, pad));
        bytes[3] = pad as u8 & 3;
        match name {
            "ReferenceState" => {
                assert_eq!(
                    from_payload::<ReferenceState>(&bytes).unwrap(),
                    reference_from_json(&g["value"])
                )
            }
            _ => assert_eq!(
                from_payload::<CurrentState>(&bytes).unwrap(),
                current_from_json(&g["value"])
            ),
        }
    }
}

#[test]
fn truncated_golden_payloads_are_errors_not_panics() {
    let g = golden();
    let bytes = hex(g["CurrentState"]["hex"].as_str().unwrap());
    for cut in 0..bytes.len() {
        assert!(from_payload::<CurrentState>(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let bytes = hex(g["ReferenceState"]["hex"].as_str().unwrap());
    for cut in 0..bytes.len() {
        assert!(from_payload::<ReferenceState>(&bytes[..cut]).is_err(), "cut at {cut}");
    }
}
