//! Coupled mimic joints ([`MimicMode::Coupled`](crate::MimicMode)): the map
//! from degrees of freedom to joint coordinates, and the buffers of the
//! degree-of-freedom results.
//!
//! With `q_full = Γ q + o` (`Γ` constant: row `j` holds joint `j`'s
//! multiplier in the column of the coordinate it follows), every
//! algorithm runs on the joint coordinates and its result is projected:
//! `τ = Γᵀ τ_full`, `M = Γᵀ M_full Γ`, `C = Γᵀ C_full(q_full, Γ q̇) Γ`
//! (the Christoffel form of `M(q)`, `Γ` being constant), `J = J_full Γ`.
//! This is the model of Pinocchio 4's mimic joints (its `JointModelMimic`
//! adds the mimic joint's motion to its primary's column). It costs the
//! full-size algorithm plus the projection; the projection is `O(n)` for
//! vectors and `O(n²)` for matrices, and allocates nothing.

use nalgebra::DMatrix;

use crate::model::Joint;
use crate::{Data, Error};

/// How a model treats its `<mimic>` joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MimicMode {
    /// A mimic joint is an **independent coordinate** like any other (the
    /// URDF dynamics convention of Pinocchio's default parser,
    /// `buildModelFromUrdf(path)`, and of the dynamics schema version 1). A
    /// controller that wants the coupling must impose it itself.
    #[default]
    Independent,
    /// A mimic joint is not a degree of freedom: `q_j = multiplier · q_p +
    /// offset` with `p` the joint it mimics (chains resolved), as
    /// Pinocchio 4's `buildModelFromUrdf(path, mimic=True)`. Every
    /// algorithm takes and returns degree-of-freedom quantities (`nv` of
    /// them): with `q_full = Γ q + o`, `M = Γᵀ M_full Γ`,
    /// `C = Γᵀ C_full Γ` (still the Christoffel form), `G = Γᵀ G_full`,
    /// `τ = Γᵀ τ_full`, `J = J_full Γ`; see
    /// `tools/conformance/schema-v2.md`.
    Coupled,
}

impl MimicMode {
    /// `"independent"` or `"coupled"`.
    pub fn as_str(self) -> &'static str {
        match self {
            MimicMode::Independent => "independent",
            MimicMode::Coupled => "coupled",
        }
    }
}

impl std::str::FromStr for MimicMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "independent" => Ok(MimicMode::Independent),
            "coupled" => Ok(MimicMode::Coupled),
            other => Err(format!(
                "mimic mode '{other}': expected \"independent\" or \"coupled\""
            )),
        }
    }
}

/// The resolved coupling of a model's moving joints.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Coupling {
    /// Per moving joint (body order): `(coordinate, multiplier, offset)`.
    pub(crate) map: Vec<(usize, f64, f64)>,
    /// Per coordinate: the moving joint it is.
    pub(crate) dof_joints: Vec<usize>,
}

impl Coupling {
    /// The coupling of `joints`' mimic tags, chains resolved; `None` when no
    /// joint has one.
    ///
    /// # Errors
    /// [`Error::InvalidMimic`] for a tag naming a joint that is not among
    /// `joints`, or a loop of tags.
    pub(crate) fn resolve(joints: &[Joint]) -> Result<Option<Self>, Error> {
        if joints.iter().all(|j| j.mimic.is_none()) {
            return Ok(None);
        }
        let index = |name: &str| joints.iter().position(|j| j.name == name);
        let dof_joints: Vec<usize> = (0..joints.len())
            .filter(|&j| joints[j].mimic.is_none())
            .collect();
        let mut map = Vec::with_capacity(joints.len());
        for (j, joint) in joints.iter().enumerate() {
            // q_j = multiplier · q_k + offset, following the tags to a joint
            // without one
            let (mut k, mut multiplier, mut offset) = (j, 1.0, 0.0);
            let mut steps = 0;
            while let Some(m) = &joints[k].mimic {
                let p = index(&m.joint).ok_or_else(|| Error::InvalidMimic {
                    joint: joints[k].name.clone(),
                    reason: format!("joint '{}' is not a moving joint of the model", m.joint),
                })?;
                offset += multiplier * m.offset;
                multiplier *= m.multiplier;
                k = p;
                steps += 1;
                if steps > joints.len() {
                    return Err(Error::InvalidMimic {
                        joint: joint.name.clone(),
                        reason: "the mimic tags form a loop".into(),
                    });
                }
            }
            // k has no tag, so it is a degree of freedom
            let dof = dof_joints
                .binary_search(&k)
                .map_err(|_| Error::InvalidMimic {
                    joint: joint.name.clone(),
                    reason: format!("joint '{}' is not a degree of freedom", joints[k].name),
                })?;
            map.push((dof, multiplier, offset));
        }
        Ok(Some(Self { map, dof_joints }))
    }

    /// `out = Γ q + o`.
    pub(crate) fn expand_q(&self, q: &[f64], out: &mut [f64]) {
        for (o, &(k, m, off)) in out.iter_mut().zip(&self.map) {
            *o = m * q[k] + off;
        }
    }

    /// `out = Γ v`.
    pub(crate) fn expand_v(&self, v: &[f64], out: &mut [f64]) {
        for (o, &(k, m, _)) in out.iter_mut().zip(&self.map) {
            *o = m * v[k];
        }
    }

    /// `out = Γᵀ full`.
    pub(crate) fn project(&self, full: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (f, &(k, m, _)) in full.iter().zip(&self.map) {
            out[k] += m * f;
        }
    }

    /// `out = Γᵀ full Γ`.
    pub(crate) fn project_matrix(&self, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        out.fill(0.0);
        for (b, &(kb, mb, _)) in self.map.iter().enumerate() {
            for (a, &(ka, ma, _)) in self.map.iter().enumerate() {
                out[(ka, kb)] += ma * mb * full[(a, b)];
            }
        }
    }

    /// `out = full Γ` (a 6 × n Jacobian).
    pub(crate) fn project_columns(&self, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        out.fill(0.0);
        for (j, &(k, m, _)) in self.map.iter().enumerate() {
            for r in 0..full.nrows() {
                out[(r, k)] += m * full[(r, j)];
            }
        }
    }
}

/// The buffers of a coupled model's [`Data`]: the joint coordinates of the
/// last call and every degree-of-freedom result.
#[derive(Debug, Clone)]
pub(crate) struct DofData {
    pub(crate) q: Vec<f64>,
    pub(crate) qd: Vec<f64>,
    pub(crate) qdd: Vec<f64>,
    pub(crate) tau: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) nle: Vec<f64>,
    pub(crate) qdd_out: Vec<f64>,
    pub(crate) mass: DMatrix<f64>,
    pub(crate) chol: DMatrix<f64>,
    pub(crate) rhs: DMatrix<f64>,
    pub(crate) coriolis: DMatrix<f64>,
    pub(crate) jac: DMatrix<f64>,
    pub(crate) jdot: DMatrix<f64>,
}

impl DofData {
    pub(crate) fn new(n_joints: usize, nv: usize) -> Self {
        Self {
            q: vec![0.0; n_joints],
            qd: vec![0.0; n_joints],
            qdd: vec![0.0; n_joints],
            tau: vec![0.0; nv],
            g: vec![0.0; nv],
            nle: vec![0.0; nv],
            qdd_out: vec![0.0; nv],
            mass: DMatrix::zeros(nv, nv),
            chol: DMatrix::zeros(nv, nv),
            rhs: DMatrix::zeros(nv, 1),
            coriolis: DMatrix::zeros(nv, nv),
            jac: DMatrix::zeros(6, nv),
            jdot: DMatrix::zeros(6, nv),
        }
    }
}

/// Runs `f` with the degree-of-freedom buffers taken out of `data` (no
/// allocation: the box moves), puts them back, and returns the part `get`
/// names.
pub(crate) fn with_dof<'a, T: ?Sized, R>(
    model: &crate::Model,
    data: &'a mut Data,
    f: impl FnOnce(&mut Data, &mut DofData) -> Result<R, Error>,
    get: impl FnOnce(&'a DofData, R) -> &'a T,
) -> Result<&'a T, Error> {
    let mut dof = data.dof.take().ok_or_else(|| data.mismatch(model))?;
    let r = f(data, &mut dof);
    let dof = data.dof.insert(dof);
    Ok(get(dof, r?))
}
