//! Joint intervals derived from workspace geometry (feature
//! `workspace-limits`): the time-varying constraints `k̲_o(t) < q(t) < k̄_o(t)`
//! of chapter 2, computed from regions a therapist can describe, with a
//! guarantee that staying inside the intervals keeps the robot inside the
//! geometry.
//!
//! **Input.** A shri-dynamics model; [`Tracked`] points and link capsules
//! (a point or segment rigidly attached to a frame, with a radius); allowed
//! [`Region`]s (their union is where the tracked bodies may be) and forbidden
//! ones (each must be avoided); a margin `m`; a reference `q_d`.
//!
//! **Output.** Per joint the room `a_i, b_i > 0` such that every `q` in the
//! box `∏ᵢ [q_d,i − a_i, q_d,i + b_i]` keeps every tracked body inside the
//! allowed set and outside every forbidden region by at least `m` —
//! [`WorkspaceLimits::derive`] — and, along a trajectory, a smooth
//! [`WorkspaceBounds`] usable as the [`BoundSource`] of the chapter-2
//! controller ([`WorkspaceLimits::tabulate`]).
//!
//! # Soundness by construction
//!
//! For a tracked point `p(q)` and the box `B`, write `Δ = q − q_d`,
//! `w_i = max(a_i, b_i)`. Along the segment from `q_d` to `q` (inside the
//! convex box):
//!
//! * the rate of `p` along joint `i` is `‖ω_i × (p − o_i)‖` (revolute, the
//!   distance to the axis) or 1 (prismatic). The distance to axis `i` changes
//!   only through the joints distal to `i`, each by at most its own rate
//!   bound `ρ_j` (revolute: a chain length, the sum of the link offsets from
//!   joint `j` to the point plus the prismatic travels between; prismatic: 1).
//!   Hence `‖p(q) − p(q_d)‖ ≤ D(w) = Σᵢ ℓᵢ wᵢ + Σ_{j} ρ_j w_j Σ_{i<j, i rev} wᵢ`,
//!   `ℓᵢ = ‖Jᵢ(q_d)‖` — a Lipschitz bound of the forward kinematics over the
//!   box, not a sample;
//! * the second derivatives are bounded the same way
//!   (`‖∂²p/∂q_i∂q_j‖ ≤ ρ_max(i,j)` for revolute `i`, 0 for prismatic `i`), so
//!   `p(q) = p(q_d) + JΔ + r`, `‖r‖ ≤ Rem(w) = D(w) − Σᵢ ℓᵢwᵢ + ½Σ_{j rev} ρ_j w_j²`.
//!
//! Each region gives **certificates**, each sufficient on its own:
//!
//! * *Lipschitz* (any region): the clearance at `q_d` minus `D(w)` stays
//!   above radius + margin (symmetric in each joint);
//! * *half-space* (a forbidden convex shape: the separating plane through the
//!   closest points; an allowed cuboid or convex hull: its faces; the axial
//!   ends of an allowed capsule): `n·p(q) ≥ h` holds if
//!   `n·p(q_d) − h + min_B(gᵀΔ) − Rem(w) ≥ 0`, `g = Jᵀn` — asymmetric: moving
//!   away from the plane costs nothing at first order;
//! * *ball* (an allowed ball, the cylinder of an allowed capsule, with a
//!   projector `P`): `‖P(p(q) − c)‖ ≤ R'` holds if
//!   `√(‖v‖² + 2 max_B(gᵀΔ) + (Σ‖PJᵢ‖wᵢ)²) + Rem(w) ≤ R'`, `v = P(p(q_d) − c)`,
//!   `g = (PJ)ᵀv` — asymmetric again.
//!
//! A link capsule is a segment: for convex allowed regions and half-space
//! certificates both end points suffice (convexity); for Lipschitz
//! certificates every point of the moved segment is within `max(D_a, D_b)`
//! of the unmoved one. A union of allowed regions is certified when one
//! component certifies the whole body. The box is then chosen inside the
//! certified set: scaled along a direction weighted by each joint's lever,
//! then along asymmetric directions that spare the sides the binding
//! certificate penalises; the box of largest log-volume `Σ ln(a_i b_i)` is
//! kept (a side shrunk to almost nothing costs as much as it gives), clipped
//! to the URDF limits and to `max_room`. Sampling is only the test (`tests/it/workspace.rs`: 10⁵
//! samples per box, seeded robots and regions).
//!
//! Along a trajectory the geometry is static, so any `q` in a certified box
//! is safe at any time: [`WorkspaceBounds`] keeps, on each grid cell, the
//! intersection of the boxes at its two ends, takes a sliding minimum (upper
//! ends) / maximum (lower ends) over neighbouring cells and blends node values
//! with a smoothstep — C¹, with exact derivatives, and never outside the
//! certified boxes.
//!
//! [`BoundSource`]: crate::bounds::BoundSource

mod certificates;
mod derive;
mod error;
mod geometry;
mod limits;
mod table;

pub use error::WorkspaceError;
pub use geometry::{Region, RegionShape, Tracked};
pub use limits::WorkspaceLimits;
pub use table::WorkspaceBounds;

/// The parry3d-f64 version of this module's API (re-exported so that callers use the same one).
pub use parry3d_f64;
