//! Robot descriptions written for shri (URDF text, bundled with the crate).
//!
//! The thesis's arms, with the choices `robots/README.md` documents where
//! the thesis is silent, plus two synthetic robots for tests and benchmarks.
//! All planar arms move in the world x–z plane with joint axes `0 −1 0`, so
//! positive angles are counter-clockwise seen with x right and z up.
//!
//! ```
//! use shri_dynamics::{robots, Model};
//! for (name, urdf) in robots::ALL {
//!     let model = Model::from_urdf_str(urdf)?;
//!     assert!(model.nv() >= 2, "{name}");
//! }
//! # Ok::<(), shri_dynamics::Error>(())
//! ```

/// The 3-DoF revolute–revolute–prismatic arm of §2.4 (chapter 2).
pub const RRP: &str = include_str!("../robots/rrp.urdf");
/// The two-link arm of §3.6 (chapter 3): m = (4, 2) kg, l = (1, 0.5) m, I = 0.2 kg m².
pub const TWO_LINK_CH3: &str = include_str!("../robots/two_link_ch3.urdf");
/// The two-link arm of §4.4 (chapter 4): L = 1 m, m = 3 kg each.
pub const TWO_LINK_CH4: &str = include_str!("../robots/two_link_ch4.urdf");
/// The two-link arm of §5.5 (chapter 5): L = 1.5 m, m = 5 kg each.
pub const TWO_LINK_CH5: &str = include_str!("../robots/two_link_ch5.urdf");
/// The two-link arm of §6.6 (chapter 6) whose inertia is the nominal `M₀` of ERRATA.
pub const TWO_LINK_CH6: &str = include_str!("../robots/two_link_ch6.urdf");
/// A synthetic 7-DoF serial arm with oblique axes, full inertias and fixed links.
pub const ARM7: &str = include_str!("../robots/arm7.urdf");
/// A synthetic branched tree (10 DoF) with every joint type and URDF corner case.
pub const TREE: &str = include_str!("../robots/tree.urdf");

/// Every bundled robot, `(name, URDF text)`.
pub const ALL: [(&str, &str); 7] = [
    ("rrp", RRP),
    ("two_link_ch3", TWO_LINK_CH3),
    ("two_link_ch4", TWO_LINK_CH4),
    ("two_link_ch5", TWO_LINK_CH5),
    ("two_link_ch6", TWO_LINK_CH6),
    ("arm7", ARM7),
    ("tree", TREE),
];
