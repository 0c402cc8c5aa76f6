//! Byte-exact checks against independently made data
//! (`tests/data/vectors.json`, see `tests/data/README.md`): CDR bytes of
//! the `rosbags` serializer, type hashes of `rosbags` and of an
//! independent REP-2016 implementation, the attachment of zenoh's own
//! serializer, tokens and GIDs.

#![allow(clippy::unwrap_used)]

use shri_ros2::msgs::{
    FLOAT64_MULTI_ARRAY, JOINT_STATE, JointState, JointStateView, MultiArrayDimension, Time,
    decode_float64_array_into, encode_float64_array,
};
use shri_ros2::wire::{self, Attachment, Endpoint, Node};

fn vectors() -> serde_json::Value {
    serde_json::from_str(include_str!("data/vectors.json")).expect("vectors.json")
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn strs(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_owned())
        .collect()
}

#[test]
fn cdr_equals_the_rosbags_serializer_byte_for_byte() {
    let v = vectors();
    let mut buf = Vec::new();
    let mut checked = 0;
    for case in v["cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let want = case["cdr_hex"].as_str().unwrap();
        let inp = &case["input"];
        match case["type"].as_str().unwrap() {
            "sensor_msgs/msg/JointState" => {
                let stamp = Time {
                    sec: inp["header"]["stamp"]["sec"].as_i64().unwrap() as i32,
                    nanosec: inp["header"]["stamp"]["nanosec"].as_u64().unwrap() as u32,
                };
                let names = strs(&inp["name"]);
                let (p, v, e) = (
                    f64s(&inp["position"]),
                    f64s(&inp["velocity"]),
                    f64s(&inp["effort"]),
                );
                JointState {
                    stamp,
                    frame_id: inp["header"]["frame_id"].as_str().unwrap(),
                    name: &names,
                    position: &p,
                    velocity: &v,
                    effort: &e,
                }
                .encode(&mut buf);
                assert_eq!(hex(&buf), want, "case {id}");
                // and decoded back, every value
                let js = JointStateView::parse(&buf).unwrap();
                assert_eq!(js.stamp, stamp, "case {id}");
                assert_eq!(js.names().collect::<Vec<_>>(), names, "case {id}");
                for i in 0..names.len() {
                    assert_eq!(js.position(i), p.get(i).copied(), "case {id}");
                    assert_eq!(js.velocity(i), v.get(i).copied(), "case {id}");
                    assert_eq!(js.effort(i), e.get(i).copied(), "case {id}");
                }
            }
            "std_msgs/msg/Float64MultiArray" => {
                let dims = inp["layout"]["dim"].as_array().unwrap();
                let labels: Vec<String> = dims
                    .iter()
                    .map(|d| d["label"].as_str().unwrap().to_owned())
                    .collect();
                let dim: Vec<MultiArrayDimension<'_>> = dims
                    .iter()
                    .zip(&labels)
                    .map(|(d, l)| MultiArrayDimension {
                        label: l,
                        size: d["size"].as_u64().unwrap() as u32,
                        stride: d["stride"].as_u64().unwrap() as u32,
                    })
                    .collect();
                let data = f64s(&inp["data"]);
                let off = inp["layout"]["data_offset"].as_u64().unwrap() as u32;
                encode_float64_array(&mut buf, &dim, off, &data);
                assert_eq!(hex(&buf), want, "case {id}");
                let mut out = vec![0.0; data.len()];
                let mut seen = Vec::new();
                let o =
                    decode_float64_array_into(&buf, |d| seen.push(d.label.to_owned()), &mut out)
                        .unwrap();
                assert_eq!((o, out, seen), (off, data, labels), "case {id}");
            }
            other => panic!("unexpected type {other}"),
        }
        checked += 1;
    }
    assert_eq!(checked, 6);
}

#[test]
fn type_hashes_equal_two_independent_computations() {
    let v = vectors();
    for ty in [JOINT_STATE, FLOAT64_MULTI_ARRAY] {
        for source in ["type_hashes", "type_hashes_independent_reimpl"] {
            assert_eq!(v[source][ty.name], ty.hash, "{} ({source})", ty.name);
        }
    }
    // the schema texts name their dependencies as rosbag2 does
    assert!(JOINT_STATE.definition.contains("\nMSG: std_msgs/Header\n"));
    assert!(
        JOINT_STATE
            .definition
            .contains("\nMSG: builtin_interfaces/Time\n")
    );
    assert!(
        FLOAT64_MULTI_ARRAY
            .definition
            .contains("\nMSG: std_msgs/MultiArrayDimension\n")
    );
}

#[test]
fn attachment_equals_zenohs_serializer() {
    let v = vectors();
    let a = &v["attachment"];
    let gid_hex = a["input"]["source_gid_hex"].as_str().unwrap();
    let mut gid = [0u8; 16];
    for (i, g) in gid.iter_mut().enumerate() {
        *g = u8::from_str_radix(&gid_hex[2 * i..2 * i + 2], 16).unwrap();
    }
    let att = Attachment {
        seq: a["input"]["sequence_number"].as_i64().unwrap(),
        timestamp_ns: a["input"]["source_timestamp_ns"].as_i64().unwrap(),
        gid,
    };
    assert_eq!(hex(&att.encode()), a["hex"].as_str().unwrap());
    assert_eq!(Attachment::decode(&att.encode()).unwrap(), att);
    // the keyed form of rmw_zenoh <= 0.2.3 decodes to the same values
    let legacy = a["legacy_pre_pr601"]["hex"].as_str().unwrap();
    let b: Vec<u8> = (0..legacy.len() / 2)
        .map(|i| u8::from_str_radix(&legacy[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    assert_eq!(b.len(), 77);
    assert_eq!(Attachment::decode(&b).unwrap(), att);
}

#[test]
fn tokens_and_gids_equal_rmw_zenohs() {
    let v = vectors();
    let l = &v["liveliness_examples"];
    let node = Node {
        domain: 0,
        zid: l["zid_placeholder"].as_str().unwrap().to_owned(),
        id: 0,
        namespace: String::new(),
        name: "shri_plant".into(),
    };
    assert_eq!(wire::node_token(&node), l["node_token"].as_str().unwrap());
    let mp = wire::endpoint_token(
        &node,
        1,
        Endpoint::Publisher,
        "/joint_states",
        &JOINT_STATE,
        wire::DEFAULT_QOS,
    );
    assert_eq!(mp, l["pub_token_default_qos"].as_str().unwrap());
    assert_eq!(
        hex(&wire::gid(&mp)),
        l["pub_token_default_qos_gid_hex"].as_str().unwrap()
    );
    assert_eq!(
        wire::topic_key(0, "/joint_states", &JOINT_STATE),
        l["data_key"].as_str().unwrap()
    );
}
