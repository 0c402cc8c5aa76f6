//! What real URDFs carry and the ROS tools accept: unknown and partial
//! elements (ignored with a warning naming them), inertias a rounding away
//! from positive semi-definite (accepted with a warning within
//! [`INERTIA_TOLERANCE`]), and mimic joints (independent by default,
//! coupled when asked).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_dynamics::*;

/// base --j1--> l1 --j2--> l2; `l1_inner` goes inside `<link name="l1">`,
/// `j2_inner` inside joint j2.
fn robot(l1_inner: &str, j2_inner: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="l1">{l1_inner}</link>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="5" velocity="3"/>{j2_inner}</joint>
</robot>"#
    )
}

const L1_INERTIAL: &str = r#"<inertial><mass value="2"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>"#;

fn load(text: &str) -> LoadedUrdf {
    Model::load_urdf_str(text, UrdfOptions::default()).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn coupled(text: &str) -> Result<LoadedUrdf, Error> {
    Model::load_urdf_str(text, UrdfOptions::default().with_mimic(MimicMode::Coupled))
}

/// A one-link robot (the base is massless) whose link tensor has the
/// eigenvalues 1, 0.5 and −ρ (kg m²): relative to the robot's scale, −ρ.
fn one_link_with_min_eigenvalue(rho: f64) -> String {
    let (a, b) = ((1.0 - rho) / 2.0, (1.0 + rho) / 2.0);
    format!(
        r#"<robot name="one"><link name="base"/>
<link name="l"><inertial><mass value="1"/><inertia ixx="{a:e}" ixy="{b:e}" ixz="0" iyy="{a:e}" iyz="0" izz="0.5"/></inertial></link>
<joint name="j" type="revolute"><parent link="base"/><child link="l"/><axis xyz="0 0 1"/></joint></robot>"#
    )
}

#[test]
fn an_inertia_within_the_tolerance_is_accepted_with_a_warning_and_used_as_written() {
    let loaded = load(&one_link_with_min_eigenvalue(1e-9));
    let [
        UrdfWarning::InertiaNotPositive {
            link,
            min_eigenvalue,
            tolerance,
            ..
        },
    ] = &loaded.warnings[..]
    else {
        panic!("{:?}", loaded.warnings);
    };
    assert_eq!(link, "l");
    assert!((min_eigenvalue + 1e-9).abs() < 1e-15, "{min_eigenvalue}");
    assert!((tolerance + INERTIA_TOLERANCE).abs() < 1e-15, "{tolerance}");
    // used as written: I_zz about the joint axis is the tensor's 0.5
    let mut data = Data::new(&loaded.model);
    let m = crba(&loaded.model, &mut data, &[0.0]).unwrap();
    assert_eq!(m[(0, 0)], 0.5);
    // a rounding-level negative (1e-13 of the tensor) is accepted silently
    assert!(
        load(&one_link_with_min_eigenvalue(1e-13))
            .warnings
            .is_empty()
    );
}

#[test]
fn a_clearly_negative_inertia_is_refused() {
    let e = Model::from_urdf_str(&one_link_with_min_eigenvalue(1e-2)).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidInertia { link, min_eigenvalue, tolerance }
            if link == "l" && (min_eigenvalue + 1e-2).abs() < 1e-12 && *tolerance < 0.0),
        "{e}"
    );
    assert!(e.to_string().contains("below the tolerance"), "{e}");
    // unless asked for: then with a warning
    let options = UrdfOptions::default().with_inertia_tolerance(f64::INFINITY);
    let loaded = Model::load_urdf_str(&one_link_with_min_eigenvalue(1e-2), options).unwrap();
    assert!(matches!(
        &loaded.warnings[..],
        [UrdfWarning::InertiaNotPositive { relative, .. }] if relative.is_infinite()
    ));
}

#[test]
fn the_tolerance_is_relative_to_the_robot_not_the_link() {
    // TIAGo's antenna link as written (mass 1 mg; its own tensor is far
    // from semi-definite, eigenvalue −3.5e-8 kg m²), on a robot whose
    // largest moving principal inertia is 0.5 kg m²: 7e-8 of the robot's scale
    let antenna = r#"<inertial><mass value="0.000001"/><inertia ixx="0.00000002371" ixy="0.00000006119" ixz="0.00000001179" iyy="0.00000002833" iyz="0.00000000774" izz="0.00000003849"/></inertial>"#;
    let heavy_l2 = r#"ixx="0.5" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.3""#;
    let l2 = r#"ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02""#;
    let heavy = robot(antenna, "").replace(l2, heavy_l2);
    let loaded = load(&heavy);
    assert!(
        matches!(&loaded.warnings[..], [UrdfWarning::InertiaNotPositive { link, min_eigenvalue, .. }]
            if link == "l1" && (*min_eigenvalue + 3.53e-8).abs() < 1e-10),
        "{:?}",
        loaded.warnings
    );
    // the same link alone on a light robot is a large part of its inertia: refused
    let light = robot(antenna, "")
        .replace("value=\"1\"", "value=\"0.0001\"")
        .replace(
            r#"ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02""#,
            r#"ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7""#,
        );
    assert!(matches!(
        Model::from_urdf_str(&light).unwrap_err(),
        Error::InvalidInertia { link, .. } if link == "l1"
    ));
    // a heavy base never moves: it does not widen the tolerance for the
    // light moving links (refused, as on the light robot)
    let heavy_base = light.replace(
        r#"<link name="base"/>"#,
        &format!(r#"<link name="base"><inertial><mass value="30"/><inertia {heavy_l2}/></inertial></link>"#),
    );
    assert!(matches!(
        Model::from_urdf_str(&heavy_base).unwrap_err(),
        Error::InvalidInertia { link, .. } if link == "l1"
    ));
}

#[test]
fn an_unknown_element_inside_a_link_loads_with_a_warning_naming_it() {
    let text = robot(
        &format!(r#"{L1_INERTIAL}<sensor name="imu" update_rate="100"><imu/></sensor>"#),
        "",
    );
    let loaded = load(&text);
    assert_eq!(loaded.model.nv(), 2);
    let [UrdfWarning::UnknownElement { element }] = &loaded.warnings[..] else {
        panic!("{:?}", loaded.warnings);
    };
    assert_eq!(element, "link 'l1' <sensor> (line 3)");
    assert!(loaded.warnings[0].to_string().contains("ignored"));
    // the same robot without it: the same model
    let plain = load(&robot(L1_INERTIAL, ""));
    assert_eq!(plain.model, loaded.model);
    assert!(plain.warnings.is_empty());
}

#[test]
fn elements_that_carry_no_dynamics_may_be_partial() {
    // a <texture/> without filename (iCub, Romeo), a mesh without scale, a
    // material by name only, a gazebo block and a transmission
    let visual = r#"<visual><geometry><mesh filename="package://m.dae"/></geometry><material name="metal"><texture/></material></visual><collision><geometry><box size="1 1 1"/></geometry></collision>"#;
    let text = robot(&format!("{L1_INERTIAL}{visual}"), "").replace(
        "</robot>",
        r#"<gazebo reference="l1"><anything/></gazebo><transmission name="t"><joint name="j1"/></transmission><material name="blue"/></robot>"#,
    );
    let loaded = load(&text);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    assert_eq!(loaded.model, load(&robot(L1_INERTIAL, "")).model);
    // a repeated <inertial>: the first counts, the second is named
    let twice = robot(&format!("{L1_INERTIAL}{L1_INERTIAL}"), "");
    let loaded = load(&twice);
    assert!(
        matches!(&loaded.warnings[..], [UrdfWarning::Repeated { element }] if element.starts_with("link 'l1' <inertial> (line 3)")),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn what_carries_kinematics_or_dynamics_is_still_required_with_its_line() {
    // ur3.urdf of example-robot-data 6.0.0: a <robot> with no name and no links
    let e = Model::from_urdf_str("<?xml version=\"1.0\"?>\n<robot xmlns:xacro=\"x\">\n</robot>")
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid URDF: <robot> (line 2): has no 'name' attribute"
    );
    let cases = [
        (
            robot(
                r#"<inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#,
                "",
            ),
            "link 'l1' <inertial> (line 3): has no <mass>",
        ),
        (
            robot(
                r#"<inertial><mass/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#,
                "",
            ),
            "link 'l1' <inertial> <mass> (line 3): has no 'value' attribute",
        ),
        (
            robot(
                r#"<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" izz="1"/></inertial>"#,
                "",
            ),
            "link 'l1' <inertial> <inertia> (line 3): has no 'iyz' attribute",
        ),
        (
            robot(L1_INERTIAL, r#"<mimic multiplier="2"/>"#),
            "joint 'j2' <mimic> (line 6): has no 'joint' attribute",
        ),
        (
            robot(L1_INERTIAL, "").replace(r#"<parent link="l1"/>"#, ""),
            "joint 'j2' (line 6): has no <parent>",
        ),
        (
            robot(L1_INERTIAL, "").replace(r#"<link name="l1">"#, "<link>"),
            "<link> (line 3): has no 'name' attribute",
        ),
    ];
    for (text, expected) in cases {
        let e = Model::from_urdf_str(&text).unwrap_err();
        assert!(matches!(e, Error::Urdf { .. }), "{e}");
        assert_eq!(e.to_string(), format!("invalid URDF: {expected}"));
    }
}

#[test]
fn a_mimic_pair_moves_together_and_has_one_degree_of_freedom() {
    let text = robot(
        L1_INERTIAL,
        r#"<mimic joint="j1" multiplier="-2" offset="0.1"/>"#,
    );
    let independent = load(&text);
    assert!(
        matches!(&independent.warnings[..], [UrdfWarning::MimicIndependent { joint, mimics }] if joint == "j2" && mimics == "j1"),
        "{:?}",
        independent.warnings
    );
    let (ind, loaded) = (independent.model, coupled(&text).unwrap());
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let cm = loaded.model;
    assert_eq!((ind.nv(), cm.nv(), cm.n_joints()), (2, 1, 2));
    assert_eq!(cm.mimic_mode(), MimicMode::Coupled);
    assert_eq!(cm.joint_names(), ["j1".to_string()]);
    assert_eq!(cm.joint_index("j2"), None);
    assert_eq!(cm.joint_coordinates(), vec![(0, 1.0, 0.0), (0, -2.0, 0.1)]);
    let (mut dc, mut di) = (Data::new(&cm), Data::new(&ind));
    let l2 = cm.require_frame("l2").unwrap();
    for q in [-0.7, 0.0, 0.4, 1.3] {
        let full = [q, -2.0 * q + 0.1];
        // the mimic link is where the independent model puts it at q_j2 = −2 q + 0.1
        forward_kinematics(&cm, &mut dc, &[q]).unwrap();
        forward_kinematics(&ind, &mut di, &full).unwrap();
        let (a, b) = (
            frame_placement(&cm, &dc, l2).unwrap(),
            frame_placement(&ind, &di, l2).unwrap(),
        );
        assert!((a.trans - b.trans).norm() < 1e-15 && (a.rot - b.rot).norm() < 1e-15);
        // M = Γᵀ M_full Γ with Γ = [1, −2]ᵀ; J = J_full Γ; τ = Γᵀ τ_full
        let mf = crba(&ind, &mut di, &full).unwrap().clone();
        let expected = mf[(0, 0)] - 4.0 * mf[(0, 1)] + 4.0 * mf[(1, 1)];
        let m = crba(&cm, &mut dc, &[q]).unwrap()[(0, 0)];
        assert!(
            (m - expected).abs() < 1e-14 * expected.abs(),
            "{m} vs {expected}"
        );
        let jf = frame_jacobian(&ind, &mut di, &full, l2, ReferenceFrame::World)
            .unwrap()
            .clone();
        let j = frame_jacobian(&cm, &mut dc, &[q], l2, ReferenceFrame::World).unwrap();
        assert_eq!(j.ncols(), 1);
        for r in 0..6 {
            assert!((j[(r, 0)] - (jf[(r, 0)] - 2.0 * jf[(r, 1)])).abs() < 1e-15);
        }
        let (qd, qdd) = (0.3, -0.8);
        let tf = rnea(&ind, &mut di, &full, &[qd, -2.0 * qd], &[qdd, -2.0 * qdd])
            .unwrap()
            .to_vec();
        let t = rnea(&cm, &mut dc, &[q], &[qd], &[qdd]).unwrap()[0];
        assert!((t - (tf[0] - 2.0 * tf[1])).abs() < 1e-13, "{t}");
        // and forward dynamics inverts it
        let back = aba(&cm, &mut dc, &[q], &[qd], &[t]).unwrap()[0];
        assert!((back - qdd).abs() < 1e-12, "{back}");
    }
    // a Data of the independent model is refused by the coupled one
    assert!(matches!(
        rnea(&cm, &mut di, &[0.0], &[0.0], &[0.0]),
        Err(Error::DataMismatch { .. })
    ));
}

#[test]
fn mimic_chains_resolve_and_bad_tags_are_named() {
    // j3 mimics j2 which mimics j1: q3 = 3 (2 q1 + 0.1) + 0.2
    let chain = robot(L1_INERTIAL, r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#).replace(
        "</robot>",
        r#"<link name="l3"/><joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><axis xyz="1 0 0"/><mimic joint="j2" multiplier="3" offset="0.2"/></joint></robot>"#,
    );
    let m = coupled(&chain).unwrap().model;
    assert_eq!(m.nv(), 1);
    let (k, mult, off) = m.joint_coordinates()[2];
    assert_eq!(k, 0);
    assert!((mult - 6.0).abs() < 1e-15 && (off - 0.5).abs() < 1e-15);
    // a tag naming no joint: ignored with a warning, an error when coupling
    let ghost = robot(L1_INERTIAL, r#"<mimic joint="ghost"/>"#);
    let loaded = load(&ghost);
    assert!(
        matches!(&loaded.warnings[..], [UrdfWarning::MimicIgnored { joint, .. }] if joint == "j2"),
        "{:?}",
        loaded.warnings
    );
    assert_eq!(loaded.model.nv(), 2);
    assert!(matches!(coupled(&ghost), Err(Error::InvalidMimic { joint, .. }) if joint == "j2"));
    // a loop of tags
    let looped = robot(L1_INERTIAL, r#"<mimic joint="j1"/>"#).replace(
        r#"<limit lower="-2" upper="2" effort="5" velocity="3"/></joint>
  <joint name="j2""#,
        r#"<limit lower="-2" upper="2" effort="5" velocity="3"/><mimic joint="j2"/></joint>
  <joint name="j2""#,
    );
    assert!(
        matches!(coupled(&looped), Err(Error::InvalidMimic { reason, .. }) if reason.contains("loop")),
        "{:?}",
        coupled(&looped).map(|l| l.model.nv())
    );
    // a tag on a fixed joint (Talos's reduced models): nothing to couple,
    // ignored with a warning in both modes, as Pinocchio ignores it
    let on_fixed = robot(L1_INERTIAL, "").replace(
        "</robot>",
        r#"<link name="tip"/><joint name="to_tip" type="fixed"><parent link="l2"/><child link="tip"/><mimic joint="j1"/></joint></robot>"#,
    );
    for loaded in [load(&on_fixed), coupled(&on_fixed).unwrap()] {
        assert!(
            matches!(&loaded.warnings[..], [UrdfWarning::MimicIgnored { joint, reason }] if joint == "to_tip" && reason.contains("fixed")),
            "{:?}",
            loaded.warnings
        );
        assert_eq!(loaded.model.nv(), 2);
    }
    // a robot without mimic tags is the same model in both modes
    let plain = robot(L1_INERTIAL, "");
    assert_eq!(coupled(&plain).unwrap().model, load(&plain).model);
}
