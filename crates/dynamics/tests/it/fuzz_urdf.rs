//! Mutated URDF text never panics: the parser returns `Ok` or a typed `Err`,
//! and a model that parses computes finite dynamics or a typed error.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use shri_dynamics::*;

const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "1e-320",
    "<",
    ">",
    "/>",
    "\"",
    "'",
    "&",
    "&amp;",
    "<joint",
    "<link",
    "</robot>",
    "type=\"fixed\"",
    "type=\"planar\"",
    "link=\"base_link\"",
    "name=\"x\"",
    " ",
    "\n",
    "0 0 0",
    "<!--",
];

#[derive(Debug, Clone)]
enum Mutation {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    Duplicate { at: usize, len: usize },
    ReplaceByte { at: usize, byte: u8 },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
        (any::<usize>(), 1usize..200).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        (any::<usize>(), 32u8..127).prop_map(|(at, byte)| Mutation::ReplaceByte { at, byte }),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut s: Vec<u8> = text.as_bytes().to_vec();
    for m in muts {
        let n = s.len().max(1);
        match *m {
            Mutation::Delete { at, len } => {
                let a = at % n;
                let b = (a + len).min(s.len());
                s.drain(a.min(s.len())..b);
            }
            Mutation::Insert { at, token } => {
                let a = (at % n).min(s.len());
                s.splice(a..a, TOKENS[token].bytes());
            }
            Mutation::Duplicate { at, len } => {
                let a = (at % n).min(s.len());
                let b = (a + len).min(s.len());
                let piece: Vec<u8> = s[a..b].to_vec();
                s.splice(b..b, piece);
            }
            Mutation::ReplaceByte { at, byte } => {
                if !s.is_empty() {
                    let a = at % s.len();
                    s[a] = byte;
                }
            }
        }
    }
    String::from_utf8_lossy(&s).into_owned()
}

fn exercise(model: &Model) {
    let n = model.nv();
    let mut data = Data::new(model);
    let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.3).collect();
    let qd = vec![0.2; n];
    let check = |r: Result<&[f64], Error>| {
        if let Ok(v) = r {
            assert!(v.iter().all(|x| x.is_finite()), "non-finite result");
        }
    };
    check(rnea(model, &mut data, &q, &qd, &qd));
    check(aba(model, &mut data, &q, &qd, &qd));
    check(gravity(model, &mut data, &q));
    if let Ok(m) = crba(model, &mut data, &q) {
        assert!(m.iter().all(|x| x.is_finite()));
    }
    let _ = coriolis_matrix(model, &mut data, &q, &qd);
    for f in 0..model.frames().len() {
        let _ = frame_jacobian(model, &mut data, &q, FrameId(f), ReferenceFrame::World);
        let _ = frame_jacobian_time_variation(
            model,
            &mut data,
            &q,
            &qd,
            FrameId(f),
            ReferenceFrame::Local,
        );
    }
    let _ = kinetic_energy(model, &mut data, &q, &qd);
    let _ = potential_energy(model, &mut data, &q);
}

proptest! {
    // fixed seed: CI runs the same 2000 cases every time
    #![proptest_config(ProptestConfig {
        cases: 2000,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_2026),
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_urdf_never_panics(robot in 0..robots::ALL.len(), muts in prop::collection::vec(mutation(), 1..6)) {
        let text = apply(robots::ALL[robot].1, &muts);
        if let Ok(model) = Model::from_urdf_str(&text) {
            exercise(&model);
        }
        // and with mimic joints coupled (the tree robot has one)
        let coupled = UrdfOptions::default().with_mimic(MimicMode::Coupled);
        if let Ok(loaded) = Model::load_urdf_str(&text, coupled) {
            exercise(&loaded.model);
        }
    }
}

#[test]
fn hand_picked_hostile_inputs_do_not_panic() {
    let cases = [
        "",
        "<",
        "<robot",
        "<robot/>",
        "<robot name='a'><link/></robot>",
        "<robot name='a'><joint/></robot>",
        "<robot name='a'><link name='x'/><joint name='j' type='revolute'/></robot>",
        "<robot name='a'><link name='x'/><joint name='j' type='revolute'><parent/><child/></joint></robot>",
        "<robot name='a'><link name='x'><inertial/></link></robot>",
        "<robot name='a'><link name='x'><inertial><mass/></inertial></link></robot>",
        "<robot name='a'><link name='x'><inertial><mass value='1'/><inertia/></inertial></link></robot>",
        "<?xml version='1.0'?><!DOCTYPE robot [<!ENTITY a 'aaaaaaaaaa'>]><robot name='&a;'/>",
        "<robot name='a' version='1.2'><link name='x'/><link name='y'/><joint name='j' type='revolute'><parent link='x'/><child link='y'/><limit lower='2' upper='1'/></joint></robot>",
        "<robot name='a' version='1.1'><link name='x'/><link name='y'/><joint name='j' type='revolute'><parent link='x'/><child link='y'/><origin quat_xyzw='0 0 0 0'/></joint></robot>",
    ];
    for c in cases {
        let _ = Model::from_urdf_str(c);
    }
}
