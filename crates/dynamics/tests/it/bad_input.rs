//! Bad input is a typed error naming the element, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_dynamics::*;

const GOOD_LINK: &str = r#"<inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

/// base --j1(revolute)--> l1 --j2(revolute)--> l2, with the given pieces replaced.
fn urdf(j1_type: &str, j1_extra: &str, l1_inertial: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="l1">{l1_inertial}</link>
  <link name="l2">{GOOD_LINK}</link>
  <joint name="j1" type="{j1_type}"><parent link="base"/><child link="l1"/>{j1_extra}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

fn parse(text: &str) -> Error {
    match Model::from_urdf_str(text) {
        Ok(_) => panic!("accepted bad URDF:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn the_good_document_parses() {
    let m = Model::from_urdf_str(&urdf(
        "revolute",
        r#"<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        GOOD_LINK,
    ))
    .unwrap();
    assert_eq!(m.nv(), 2);
    assert_eq!(m.joints()[0].limits.upper, 1.0);
}

#[test]
fn malformed_xml_names_the_position() {
    let e = parse("<robot name='r'><link name='a'></robot>");
    assert!(
        matches!(&e, Error::Xml { position, .. } if position.starts_with("1:")),
        "{e}"
    );
    let e = parse("<notarobot/>");
    assert!(matches!(&e, Error::Xml { .. }), "{e}");
    let e = parse("");
    assert!(matches!(&e, Error::Xml { .. }), "{e}");
}

#[test]
fn unknown_and_unsupported_joint_types_name_the_joint() {
    let e = parse(&urdf("screw", "", GOOD_LINK));
    assert_eq!(
        e,
        Error::UnknownJointType {
            joint: "j1".into(),
            joint_type: "screw".into()
        }
    );
    for t in ["floating", "planar"] {
        let e = parse(&urdf(t, "", GOOD_LINK));
        assert!(
            matches!(&e, Error::Unsupported { joint, joint_type, .. } if joint == "j1" && joint_type == t),
            "{e}"
        );
    }
}

#[test]
fn missing_links_cycles_and_roots_are_named() {
    let text = urdf("revolute", "", GOOD_LINK)
        .replace(r#"<parent link="base"/>"#, r#"<parent link="nowhere"/>"#);
    assert_eq!(
        parse(&text),
        Error::MissingLink {
            joint: "j1".into(),
            role: "parent",
            link: "nowhere".into()
        }
    );
    let text = urdf("revolute", "", GOOD_LINK)
        .replace(r#"<child link="l2"/>"#, r#"<child link="ghost"/>"#);
    assert_eq!(
        parse(&text),
        Error::MissingLink {
            joint: "j2".into(),
            role: "child",
            link: "ghost".into()
        }
    );
    // several roots: an extra unattached link
    let text = urdf("revolute", "", GOOD_LINK).replace(
        r#"<link name="base"/>"#,
        r#"<link name="base"/><link name="stray"/>"#,
    );
    assert_eq!(
        parse(&text),
        Error::MultipleRoots {
            roots: vec!["base".into(), "stray".into()]
        }
    );
    // a cycle hanging off nothing: a -> b -> a, plus the real tree
    let text = urdf("revolute", "", GOOD_LINK).replace(
        "</robot>",
        r#"<link name="a"/><link name="b"/>
<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    );
    assert!(matches!(parse(&text), Error::Cycle { .. }));
    // a link with two parents
    let text = urdf("revolute", "", GOOD_LINK).replace(
        "</robot>",
        r#"<joint name="j3" type="fixed"><parent link="base"/><child link="l2"/></joint></robot>"#,
    );
    assert_eq!(
        parse(&text),
        Error::MultipleParents {
            link: "l2".into(),
            first: "j2".into(),
            second: "j3".into()
        }
    );
    // duplicate names
    let text =
        urdf("revolute", "", GOOD_LINK).replace(r#"<link name="l2">"#, r#"<link name="l1">"#);
    assert!(matches!(
        parse(&text),
        Error::DuplicateName { kind: "link", .. }
    ));
    let text =
        urdf("revolute", "", GOOD_LINK).replace(r#"<joint name="j2""#, r#"<joint name="j1""#);
    assert!(matches!(
        parse(&text),
        Error::DuplicateName { kind: "joint", .. }
    ));
    assert_eq!(parse("<robot name='empty'/>"), Error::NoRoot);
}

#[test]
fn bad_inertias_are_named() {
    let neg = GOOD_LINK.replace(r#"<mass value="1"/>"#, r#"<mass value="-2"/>"#);
    assert_eq!(
        parse(&urdf("revolute", "", &neg)),
        Error::NegativeMass {
            link: "l1".into(),
            mass: -2.0
        }
    );
    let indefinite = GOOD_LINK.replace(r#"iyy="0.01""#, r#"iyy="-0.5""#);
    assert!(
        matches!(parse(&urdf("revolute", "", &indefinite)), Error::InvalidInertia { link, .. } if link == "l1")
    );
    // the root link is welded to the world, but a bad inertia there is still an error
    let text = urdf("revolute", "", GOOD_LINK).replace(
        r#"<link name="base"/>"#,
        &format!(
            r#"<link name="base">{}</link>"#,
            GOOD_LINK.replace(r#"value="1""#, r#"value="-1""#)
        ),
    );
    assert_eq!(
        parse(&text),
        Error::NegativeMass {
            link: "base".into(),
            mass: -1.0
        }
    );
    let off = GOOD_LINK.replace(r#"ixy="0""#, r#"ixy="0.5""#);
    assert!(matches!(
        parse(&urdf("revolute", "", &off)),
        Error::InvalidInertia { .. }
    ));
}

#[test]
fn non_finite_numbers_are_named_with_element_and_attribute() {
    let cases = [
        (
            urdf("revolute", r#"<origin xyz="nan 0 0"/>"#, GOOD_LINK),
            "xyz",
            "joint 'j1' <origin>",
        ),
        (
            urdf("revolute", r#"<origin rpy="0 inf 0"/>"#, GOOD_LINK),
            "rpy",
            "joint 'j1' <origin>",
        ),
        (
            urdf("revolute", r#"<axis xyz="0 NaN 1"/>"#, GOOD_LINK),
            "xyz",
            "joint 'j1' <axis>",
        ),
        (
            urdf("revolute", r#"<axis xyz="0 1"/>"#, GOOD_LINK),
            "xyz",
            "joint 'j1' <axis>",
        ),
        (
            urdf("revolute", r#"<axis xyz="0 x 1"/>"#, GOOD_LINK),
            "xyz",
            "joint 'j1' <axis>",
        ),
        (
            urdf(
                "revolute",
                r#"<limit lower="-inf" upper="1" effort="1" velocity="1"/>"#,
                GOOD_LINK,
            ),
            "lower",
            "joint 'j1' <limit>",
        ),
        (
            urdf(
                "revolute",
                "",
                &GOOD_LINK.replace(r#"value="1""#, r#"value="inf""#),
            ),
            "value",
            "link 'l1' <inertial> <mass>",
        ),
        (
            urdf(
                "revolute",
                "",
                &GOOD_LINK.replace(r#"izz="0.01""#, r#"izz="1e999""#),
            ),
            "izz",
            "link 'l1' <inertial> <inertia>",
        ),
        (
            urdf(
                "revolute",
                "",
                &GOOD_LINK.replace(
                    r#"<origin xyz="0.1 0 0"/>"#,
                    r#"<origin xyz="0.1 -nan 0"/>"#,
                ),
            ),
            "xyz",
            "link 'l1' <inertial> <origin>",
        ),
    ];
    for (text, attr, element) in cases {
        match parse(&text) {
            Error::NonFinite {
                element: e,
                attribute,
                ..
            } => {
                assert_eq!(attribute, attr);
                assert!(e.starts_with(element), "{e} vs {element}");
                assert!(e.contains("(line "), "{e}");
            }
            other => panic!("expected NonFinite for {attr}, got {other}"),
        }
    }
}

#[test]
fn axes_and_limits() {
    let e = parse(&urdf("revolute", r#"<axis xyz="0 0 0"/>"#, GOOD_LINK));
    assert_eq!(e, Error::ZeroAxis { joint: "j1".into() });
    // a zero axis on a fixed joint is fine
    let m = Model::from_urdf_str(&urdf("fixed", r#"<axis xyz="0 0 0"/>"#, GOOD_LINK)).unwrap();
    assert_eq!(m.nv(), 1);
    // negative axes and unnormalised axes are normalised
    let m = Model::from_urdf_str(&urdf(
        "prismatic",
        r#"<axis xyz="0 0 -2"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        GOOD_LINK,
    ))
    .unwrap();
    assert_eq!(m.joints()[0].axis, Vec3::new(0.0, 0.0, -1.0));
    let e = parse(&urdf(
        "revolute",
        r#"<limit lower="1" upper="-1" effort="1" velocity="1"/>"#,
        GOOD_LINK,
    ));
    assert!(
        matches!(e, Error::InvalidLimits { .. } | Error::Urdf { .. }),
        "{e}"
    );
    // huge and tiny axes normalise without overflow or underflow
    let m = Model::from_urdf_str(&urdf(
        "revolute",
        r#"<axis xyz="1e308 -1e308 0"/>"#,
        GOOD_LINK,
    ))
    .unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((m.joints()[0].axis - Vec3::new(h, -h, 0.0)).norm() < 1e-15);
    let m =
        Model::from_urdf_str(&urdf("revolute", r#"<axis xyz="0 1e-320 0"/>"#, GOOD_LINK)).unwrap();
    assert_eq!(m.joints()[0].axis, Vec3::new(0.0, 1.0, 0.0));
    // no <limit>: unlimited; continuous: never position-limited
    let m = Model::from_urdf_str(&urdf("revolute", "", GOOD_LINK)).unwrap();
    assert_eq!(m.joints()[0].limits, JointLimits::NONE);
    let m = Model::from_urdf_str(&urdf(
        "continuous",
        r#"<limit effort="3" velocity="4"/>"#,
        GOOD_LINK,
    ))
    .unwrap();
    let l = m.joints()[0].limits;
    assert!(
        l.lower == f64::NEG_INFINITY
            && l.upper == f64::INFINITY
            && l.effort == 3.0
            && l.velocity == 4.0
    );
}

#[test]
fn fixed_joints_merge_inertia_and_keep_frames() {
    // the same body as one link, or split in two across a fixed joint
    let whole = urdf("revolute", r#"<axis xyz="0 0 1"/>"#, GOOD_LINK);
    let split = whole.replace(
        "</robot>",
        r#"<link name="tool"><inertial><origin xyz="0.05 0.02 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
<joint name="to_tool" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.3 0 0.1" rpy="0.2 0 0.4"/></joint></robot>"#,
    );
    let a = Model::from_urdf_str(&whole).unwrap();
    let b = Model::from_urdf_str(&split).unwrap();
    assert_eq!(a.nv(), b.nv());
    assert_eq!(b.fixed_joints(), ["to_tool".to_string()]);
    let tool = b.require_frame("tool").unwrap();
    assert_eq!(b.frames()[tool.0].body, 2);
    assert!((b.body_inertia(2).mass - a.body_inertia(2).mass - 0.5).abs() < 1e-15);
    // with gravity in the joints' plane, the extra gravity torque is exactly the
    // moment of the tool's weight about each joint axis: −a·((c − o) × m g)
    let (mut a, mut b) = (a, b);
    let g = Vec3::new(0.0, -9.81, 0.0);
    a.set_gravity(g);
    b.set_gravity(g);
    let q = [0.3, 0.2];
    let (mut da, mut db) = (Data::new(&a), Data::new(&b));
    let ga = gravity(&a, &mut da, &q).unwrap().to_vec();
    let gb = gravity(&b, &mut db, &q).unwrap().to_vec();
    forward_kinematics(&b, &mut db, &q).unwrap();
    let c = frame_placement(&b, &db, tool)
        .unwrap()
        .apply(&Vec3::new(0.05, 0.02, 0.0));
    for k in 0..2 {
        let x = db.body_placements()[k + 1];
        let axis = x.rot * b.joints()[k].axis;
        let expected = -axis.dot(&((c - x.trans).cross(&(g * 0.5))));
        assert!(
            (gb[k] - ga[k] - expected).abs() < 1e-12,
            "joint {k}: {} vs {expected}",
            gb[k] - ga[k]
        );
    }
    assert!((gb[0] - ga[0]).abs() > 0.1);
}

#[test]
fn api_arguments_are_checked() {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let mut data = Data::new(&model);
    assert_eq!(
        rnea(&model, &mut data, &[0.0], &[0.0, 0.0], &[0.0, 0.0]).unwrap_err(),
        Error::InputSize {
            argument: "q",
            expected: 2,
            actual: 1
        }
    );
    match aba(
        &model,
        &mut data,
        &[0.0, 0.0],
        &[0.0, f64::NAN],
        &[0.0, 0.0],
    )
    .unwrap_err()
    {
        Error::NonFiniteInput {
            argument,
            index,
            joint,
            ..
        } => {
            assert_eq!((argument, index), ("qd", 1));
            assert_eq!(joint, model.joint_names()[1]);
        }
        e => panic!("{e}"),
    }
    assert!(matches!(
        crba(&model, &mut data, &[f64::INFINITY, 0.0]),
        Err(Error::NonFiniteInput {
            argument: "q",
            index: 0,
            ..
        })
    ));
    assert!(matches!(
        coriolis_matrix(&model, &mut data, &[0.0; 2], &[0.0; 3]),
        Err(Error::InputSize { argument: "qd", .. })
    ));
    assert!(matches!(
        gravity(&model, &mut data, &[]),
        Err(Error::InputSize { .. })
    ));
    assert!(matches!(
        frame_jacobian(
            &model,
            &mut data,
            &[0.0; 2],
            FrameId(99),
            ReferenceFrame::World
        ),
        Err(Error::UnknownFrame { .. })
    ));
    // a Data made for another model
    let other = Model::from_urdf_str(robots::ARM7).unwrap();
    let mut wrong = Data::new(&other);
    assert!(matches!(
        rnea(&model, &mut wrong, &[0.0; 2], &[0.0; 2], &[0.0; 2]),
        Err(Error::DataMismatch { .. })
    ));
    // frames and solvers of another model
    assert!(matches!(
        frame_placement(&model, &data, FrameId(99)),
        Err(Error::UnknownFrame { .. })
    ));
    assert!(matches!(
        frame_placement(&model, &wrong, FrameId(0)),
        Err(Error::DataMismatch { .. })
    ));
    assert!(matches!(
        update_frame_placements(&model, &mut wrong),
        Err(Error::DataMismatch { .. })
    ));
    let ee = other.deepest_leaf().unwrap();
    let mut ts = shri_dynamics::task_space::TaskSpace::new(&other, ee, &[0, 1, 2], 1e-6).unwrap();
    assert!(matches!(
        ts.compute(&model, &mut data, &[0.0; 2], &[0.0; 2]),
        Err(Error::SolverMismatch { .. })
    ));
    let mut ik = shri_dynamics::ik::DlsIk::new(&other, shri_dynamics::ik::DlsConfig::default());
    let target = shri_dynamics::ik::IkTarget {
        frame: FrameId(1),
        position: Vec3::new(0.5, 0.0, 0.0),
        rotation: None,
    };
    let mut q = [0.0; 2];
    assert!(matches!(
        ik.solve(&model, &mut data, &target, &[0.0; 2], &mut q),
        Err(Error::SolverMismatch { .. })
    ));
    let mut ik = shri_dynamics::ik::DlsIk::new(&model, shri_dynamics::ik::DlsConfig::default());
    let nan_target = shri_dynamics::ik::IkTarget {
        position: Vec3::new(f64::NAN, 0.0, 0.0),
        ..target
    };
    assert!(matches!(
        ik.solve(&model, &mut data, &nan_target, &[0.0; 2], &mut q),
        Err(Error::NonFiniteInput {
            argument: "target",
            ..
        })
    ));
    // a massless subtree makes M singular: ABA says so instead of dividing by zero
    let mut b = ModelBuilder::new("massless", "base");
    b.add_joint(
        "base",
        "j",
        JointType::Revolute,
        Transform::IDENTITY,
        Vec3::z(),
        "l",
        Inertia::ZERO,
    )
    .unwrap();
    let m = b.build().unwrap();
    let mut d = Data::new(&m);
    assert!(matches!(
        aba(&m, &mut d, &[0.0], &[0.0], &[1.0]),
        Err(Error::SingularMassMatrix { .. })
    ));
}
