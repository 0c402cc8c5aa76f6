//! Properties of the network: basis values, symmetry, the Lemma 3.5 bound,
//! and typed errors for bad construction input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use shri_nn::{Error, Layout, RbfNetwork};

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// A network of any layout: m ≤ 15 inputs, centres in [−3, 3]ᵐ.
fn any_network() -> impl Strategy<Value = RbfNetwork> {
    let diagonal = (1usize..=15, 1usize..=40, 1.5f64..20.0).prop_map(|(m, l, psi)| {
        RbfNetwork::new(m, l, &Layout::Diagonal { lo: -3.0, hi: 3.0 }, psi).unwrap()
    });
    let lattice = (1usize..=4, 1usize..=5, 1.5f64..20.0).prop_map(|(m, per_dim, psi)| {
        let l = per_dim.pow(m as u32);
        let layout = Layout::Lattice {
            lo: vec![-3.0; m],
            hi: vec![3.0; m],
            per_dim,
        };
        RbfNetwork::new(m, l, &layout, psi).unwrap()
    });
    let random =
        (1usize..=15, 1usize..=40, 1.5f64..20.0, any::<u64>()).prop_map(|(m, l, psi, seed)| {
            let layout = Layout::Random {
                lo: vec![-3.0; m],
                hi: vec![3.0; m],
                seed,
            };
            RbfNetwork::new(m, l, &layout, psi).unwrap()
        });
    prop_oneof![diagonal, lattice, random]
}

/// A network with per-node widths, and an input for it in [−4, 4]ᵐ.
fn network_and_input() -> impl Strategy<Value = (RbfNetwork, Vec<f64>)> {
    any_network()
        .prop_flat_map(|net| {
            let (m, l) = (net.n_inputs(), net.n_nodes());
            (
                Just(net),
                prop::collection::vec(1.5f64..20.0, l),
                prop::collection::vec(-4.0f64..4.0, m),
            )
        })
        .prop_map(|(net, widths, z)| (net.with_widths(widths).unwrap(), z))
}

/// Dense, wide and narrow networks in 1–3 dimensions, where the Lemma 3.5
/// bound is closest to ‖h‖ (many nodes within a width of Z).
fn dense_network_and_input() -> impl Strategy<Value = (RbfNetwork, Vec<f64>)> {
    (1usize..=3, 2usize..=12, 0.05f64..3.0, 0.05f64..8.0).prop_flat_map(
        |(m, per_dim, spacing, psi)| {
            let half = 0.5 * spacing * (per_dim - 1) as f64;
            let layout = Layout::Lattice {
                lo: vec![-half; m],
                hi: vec![half; m],
                per_dim,
            };
            let net = RbfNetwork::new(m, per_dim.pow(m as u32), &layout, psi).unwrap();
            let reach = half + 2.0 * psi;
            (Just(net), prop::collection::vec(-reach..reach, m))
        },
    )
}

proptest! {
    // fixed seed: CI runs the same cases every time
    #![proptest_config(ProptestConfig {
        cases: 1000,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0102),
        ..ProptestConfig::default()
    })]

    /// (1.2): every h_j in (0, 1] (no underflow for |Z − ϑ|²/ψ² ≤ 15·49/2.25).
    #[test]
    fn basis_values_in_unit_interval((net, z) in network_and_input()) {
        let mut h = vec![0.0; net.n_nodes()];
        net.basis(&z, &mut h);
        for (j, &v) in h.iter().enumerate() {
            prop_assert!(v > 0.0 && v <= 1.0, "h[{}] = {}", j, v);
            let d2: f64 = z.iter().zip(net.centre(j)).map(|(a, b)| (a - b) * (a - b)).sum();
            let want = (-d2 / (net.widths()[j] * net.widths()[j])).exp();
            prop_assert!((v - want).abs() <= 1e-14, "h[{}] = {} vs {}", j, v, want);
        }
    }

    /// (1.2) depends on Z − ϑ_j only through its norm: h_j(ϑ_j + d) = h_j(ϑ_j − d),
    /// and h_j(ϑ_j) = 1.
    #[test]
    fn basis_symmetric_in_z_minus_centre(
        (net, d) in network_and_input(),
        node in any::<prop::sample::Index>(),
    ) {
        let j = node.index(net.n_nodes());
        let c = net.centre(j).to_vec();
        let plus: Vec<f64> = c.iter().zip(&d).map(|(c, d)| c + d).collect();
        let minus: Vec<f64> = c.iter().zip(&d).map(|(c, d)| c - d).collect();
        let mut hp = vec![0.0; net.n_nodes()];
        let mut hm = hp.clone();
        net.basis(&plus, &mut hp);
        net.basis(&minus, &mut hm);
        prop_assert!((hp[j] - hm[j]).abs() <= 1e-13, "{} vs {}", hp[j], hm[j]);
        let psi = net.widths()[j];
        let want = (-d.iter().map(|x| x * x).sum::<f64>() / (psi * psi)).exp();
        prop_assert!((hp[j] - want).abs() <= 1e-13);
        net.basis(&c, &mut hp);
        prop_assert_eq!(hp[j], 1.0);
    }

    /// Lemma 3.5, (3.5): ‖h(Z)‖ ≤ σ_rbf for any Z.
    #[test]
    fn basis_norm_never_exceeds_sigma_rbf((net, z) in network_and_input()) {
        let mut h = vec![0.0; net.n_nodes()];
        net.basis(&z, &mut h);
        let s = net.sigma_rbf();
        prop_assert!(norm(&h) <= s, "‖h‖ = {} > σ_rbf = {}", norm(&h), s);
        prop_assert!(norm(&h) <= net.basis_norm_bound() * (1.0 + 1e-15));
    }

    /// Lemma 3.5 where it is least slack: dense lattices, wide and narrow.
    #[test]
    fn sigma_rbf_holds_on_dense_lattices((net, z) in dense_network_and_input()) {
        let mut h = vec![0.0; net.n_nodes()];
        net.basis(&z, &mut h);
        let s = net.sigma_rbf();
        prop_assert!(norm(&h) <= s, "‖h‖ = {} > σ_rbf = {}", norm(&h), s);
    }
}

#[test]
fn sigma_rbf_is_a_real_bound_for_a_dense_wide_lattice() {
    // 1-D, 201 centres 0.1 apart, ψ = 2: ‖h‖ ≈ (ψ/(2ρ) √(π/2))^½ ≈ 5.0 at the
    // middle; σ_rbf ≈ 3 (½ + (ψ/ρ) √(π/8)) ≈ 77 — within a factor 16, so the
    // property tests above do exercise the bound rather than its k = 0 term.
    let layout = Layout::Lattice {
        lo: vec![-10.0],
        hi: vec![10.0],
        per_dim: 201,
    };
    let net = RbfNetwork::new(1, 201, &layout, 2.0).unwrap();
    let mut h = vec![0.0; 201];
    net.basis(&[0.0], &mut h);
    let (n, s) = (norm(&h), net.sigma_rbf());
    assert!((net.rho() - 0.05).abs() < 1e-12);
    assert!(n > 4.9 && n < 5.1, "‖h‖ = {n}");
    assert!(s > n && s < 16.0 * n, "σ_rbf = {s}, ‖h‖ = {n}");
}

#[test]
fn thesis_networks_sizes_and_bound() {
    // §2.4: 10 nodes on Z₁ ∈ ℝ⁹ and Z₂ ∈ ℝ¹⁵, diagonal in [−3, 3], ψ = 10
    for m in [9, 15] {
        let net = RbfNetwork::new(m, 10, &Layout::Diagonal { lo: -3.0, hi: 3.0 }, 10.0).unwrap();
        assert_eq!((net.n_inputs(), net.n_nodes()), (m, 10));
        assert_eq!(net.centres().len(), 10 * m);
        assert_eq!(net.widths(), &[10.0; 10]);
        // consecutive diagonal nodes are (6/9)√m apart
        let rho = 0.5 * (6.0 / 9.0) * (m as f64).sqrt();
        assert!((net.rho() - rho).abs() < 1e-12);
        let s = net.sigma_rbf();
        assert!(s.is_finite() && s >= 3.0 * m as f64 * 2f64.powi(m as i32 - 1));
        assert_eq!(net.basis_norm_bound(), 10f64.sqrt());
    }
}

#[test]
fn bad_input_gives_typed_errors() {
    let diag = Layout::Diagonal { lo: -3.0, hi: 3.0 };
    assert_eq!(
        RbfNetwork::new(0, 10, &diag, 1.0),
        Err(Error::Zero { what: "n_inputs" })
    );
    assert_eq!(
        RbfNetwork::new(9, 0, &diag, 1.0),
        Err(Error::Zero { what: "n_nodes" })
    );
    for width in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        match RbfNetwork::new(9, 10, &diag, width) {
            Err(Error::Width { value }) => assert!(value.is_nan() || value == width),
            other => panic!("width {width}: {other:?}"),
        }
    }
    assert_eq!(
        RbfNetwork::new(2, 3, &Layout::Diagonal { lo: 1.0, hi: -1.0 }, 1.0),
        Err(Error::EmptyBox {
            dim: 0,
            lo: 1.0,
            hi: -1.0
        })
    );
    assert!(matches!(
        RbfNetwork::new(
            2,
            3,
            &Layout::Diagonal {
                lo: f64::NAN,
                hi: 1.0
            },
            1.0
        ),
        Err(Error::NonFiniteBound {
            what: "lo",
            dim: 0,
            ..
        })
    ));
    let lattice = |lo: Vec<f64>, hi: Vec<f64>, per_dim| Layout::Lattice { lo, hi, per_dim };
    assert_eq!(
        RbfNetwork::new(2, 4, &lattice(vec![0.0], vec![1.0, 1.0], 2), 1.0),
        Err(Error::Size {
            what: "lo",
            expected: 2,
            actual: 1
        })
    );
    assert_eq!(
        RbfNetwork::new(
            2,
            4,
            &lattice(vec![0.0; 2], vec![1.0, f64::INFINITY], 2),
            1.0
        ),
        Err(Error::NonFiniteBound {
            what: "hi",
            dim: 1,
            value: f64::INFINITY
        })
    );
    assert_eq!(
        RbfNetwork::new(2, 4, &lattice(vec![0.0; 2], vec![1.0; 2], 0), 1.0),
        Err(Error::Zero { what: "per_dim" })
    );
    assert_eq!(
        RbfNetwork::new(2, 10, &lattice(vec![0.0; 2], vec![1.0; 2], 3), 1.0),
        Err(Error::LatticeSize {
            per_dim: 3,
            n_inputs: 2,
            lattice_nodes: 9,
            n_nodes: 10
        })
    );
    assert_eq!(
        RbfNetwork::new(80, 10, &lattice(vec![0.0; 80], vec![1.0; 80], 3), 1.0),
        Err(Error::LatticeOverflow {
            per_dim: 3,
            n_inputs: 80
        })
    );
    let random = Layout::Random {
        lo: vec![0.0, 2.0],
        hi: vec![1.0, 1.0],
        seed: 1,
    };
    assert_eq!(
        RbfNetwork::new(2, 5, &random, 1.0),
        Err(Error::EmptyBox {
            dim: 1,
            lo: 2.0,
            hi: 1.0
        })
    );
    let explicit = Layout::Explicit(vec![vec![0.0, 0.0], vec![1.0, 1.0]]);
    assert_eq!(
        RbfNetwork::new(2, 3, &explicit, 1.0),
        Err(Error::Size {
            what: "centres",
            expected: 3,
            actual: 2
        })
    );
    let explicit = Layout::Explicit(vec![vec![0.0, 0.0], vec![1.0]]);
    assert_eq!(
        RbfNetwork::new(2, 2, &explicit, 1.0),
        Err(Error::CentreSize {
            node: 1,
            expected: 2,
            actual: 1
        })
    );
    let explicit = Layout::Explicit(vec![vec![0.0, 0.0], vec![1.0, f64::NEG_INFINITY]]);
    assert_eq!(
        RbfNetwork::new(2, 2, &explicit, 1.0),
        Err(Error::NonFiniteCentre {
            node: 1,
            dim: 1,
            value: f64::NEG_INFINITY
        })
    );
    let net = RbfNetwork::new(2, 3, &diag, 1.0).unwrap();
    assert_eq!(
        net.clone().with_widths(vec![1.0; 2]),
        Err(Error::Size {
            what: "widths",
            expected: 3,
            actual: 2
        })
    );
    assert_eq!(
        net.with_widths(vec![1.0, 0.0, 2.0]),
        Err(Error::NodeWidth {
            node: 1,
            value: 0.0
        })
    );
    // and the messages say what and where
    let e = RbfNetwork::new(2, 10, &lattice(vec![0.0; 2], vec![1.0; 2], 3), 1.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a lattice of 3 points per dimension in 2 dimensions has 9 nodes, but n_nodes = 10"
    );
}

#[test]
fn node_count_tells_the_lattice_size() {
    let l = Layout::Lattice {
        lo: vec![0.0; 3],
        hi: vec![1.0; 3],
        per_dim: 4,
    };
    assert_eq!(l.node_count(3), Some(64));
    let net = RbfNetwork::new(3, l.node_count(3).unwrap(), &l, 0.5).unwrap();
    assert_eq!(net.n_nodes(), 64);
    assert_eq!(Layout::Diagonal { lo: 0.0, hi: 1.0 }.node_count(3), None);
    assert_eq!(Layout::Explicit(vec![vec![0.0]; 7]).node_count(1), Some(7));
}

#[test]
fn evaluate_is_basis_then_output() {
    let net = RbfNetwork::new(
        3,
        4,
        &Layout::Random {
            lo: vec![-1.0; 3],
            hi: vec![1.0; 3],
            seed: 9,
        },
        0.8,
    )
    .unwrap();
    let w: Vec<f64> = (0..8).map(|i| i as f64 * 0.25 - 1.0).collect();
    let z = [0.3, -0.1, 0.7];
    let (mut h, mut y) = ([0.0; 4], [0.0; 2]);
    net.evaluate(&w, &z, &mut h, &mut y);
    for k in 0..2 {
        let want: f64 = (0..4).map(|j| w[j * 2 + k] * h[j]).sum();
        assert!((y[k] - want).abs() < 1e-15);
    }
}
