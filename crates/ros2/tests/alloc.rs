//! Encoding and decoding allocate nothing once the buffer has grown:
//! `JointState` and `Float64MultiArray` both ways, the attachment, counted
//! by a global allocator.
#![allow(clippy::unwrap_used)]

use shri_core::testing::allocations;
use shri_ros2::msgs::{
    JointState, JointStateView, MultiArrayDimension, Time, decode_float64_array_into,
    encode_float64_array,
};
use shri_ros2::wire::Attachment;

#[global_allocator]
static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;

#[test]
fn messages_allocate_nothing_after_warm_up() {
    let names: Vec<String> = (1..=7).map(|i| format!("iiwa_joint_{i}")).collect();
    let (mut p, mut v, e) = (vec![0.1; 7], vec![0.2; 7], vec![0.3; 7]);
    let mut buf = Vec::new();
    let mut cmd = Vec::new();
    let mut u = [0.0; 7];
    let mut sum = 0.0;
    let mut step = |k: i64, buf: &mut Vec<u8>, cmd: &mut Vec<u8>| {
        p[0] = k as f64 * 1e-3;
        v[0] = -p[0];
        JointState {
            stamp: Time::from_nanos(k * 1_000_000),
            frame_id: "world",
            name: &names,
            position: &p,
            velocity: &v,
            effort: &e,
        }
        .encode(buf);
        let js = JointStateView::parse(buf).unwrap();
        for (i, n) in js.names().enumerate() {
            sum += js.position(i).unwrap() + js.velocity(i).unwrap() + n.len() as f64;
        }
        encode_float64_array(
            cmd,
            &[MultiArrayDimension {
                label: "joints",
                size: 7,
                stride: 7,
            }],
            0,
            &p,
        );
        decode_float64_array_into(cmd, |d| sum += f64::from(d.size), &mut u).unwrap();
        let a = Attachment {
            seq: k,
            timestamp_ns: k,
            gid: [1; 16],
        };
        sum += Attachment::decode(&a.encode()).unwrap().seq as f64 + u[0];
    };
    // warm-up: the buffers grow to their size
    step(0, &mut buf, &mut cmd);
    let n = allocations(|| {
        for k in 1..1000 {
            step(k, &mut buf, &mut cmd);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 999 messages");
    assert!(sum.is_finite());
}
