//! Feature `serde`: the configuration reads from a data file, and what it
//! reads is validated like any other configuration.
#![cfg(feature = "serde")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_aan::{AanConfig, AanController, Error, WeightLaw};
use shri_dynamics::{Model, robots};
use shri_nn::CentreLayout;

const SECTION_6_6: &str = r#"{
    "kp": [9.0, 0.0, 0.0, 9.0],
    "kv": [6.0, 0.0, 0.0, 6.0],
    "q": [50.0, 0.0, 0.0, 0.0,  0.0, 50.0, 0.0, 0.0,  0.0, 0.0, 50.0, 0.0,  0.0, 0.0, 0.0, 50.0],
    "law": { "kind": "assist_as_needed", "gamma": 10.0, "iota": 100.0, "sigma": 0.001 },
    "network": { "n_nodes": 30, "width": 1.0, "layout": { "kind": "diagonal", "lo": -1.0, "hi": 1.0 } }
}"#;

#[test]
fn the_6_6_configuration_reads_and_builds() {
    let cfg: AanConfig = serde_json::from_str(SECTION_6_6).unwrap();
    assert_eq!(
        cfg.law,
        WeightLaw::AssistAsNeeded {
            gamma: 10.0,
            iota: 100.0,
            sigma: 0.001
        }
    );
    assert_eq!(
        cfg.network.layout,
        CentreLayout::Diagonal { lo: -1.0, hi: 1.0 }
    );
    assert_eq!(cfg.initial_weight, 0.0);
    let model = Model::from_urdf_str(robots::TWO_LINK_CH6).unwrap();
    assert!(AanController::new(model.clone(), cfg).is_ok());
    // a negative gain reads, and is refused when the controller is built
    let bad: AanConfig =
        serde_json::from_str(&SECTION_6_6.replace("[6.0, 0.0, 0.0, 6.0]", "[6.0, 0.0, 0.0, -6.0]"))
            .unwrap();
    assert!(matches!(
        AanController::new(model, bad),
        Err(Error::NotHurwitz { .. })
    ));
    // unknown fields are refused
    let typo = SECTION_6_6.replace("\"kv\"", "\"k_v\"");
    assert!(serde_json::from_str::<AanConfig>(&typo).is_err());
    let plain: WeightLaw =
        serde_json::from_str(r#"{ "kind": "plain", "gamma": 10.0, "sigma": 0.0 }"#).unwrap();
    assert_eq!(plain.iota(), None);
}
