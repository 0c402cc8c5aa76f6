//! The plant side: a [`Backend`] (a simulated [`shri_core::Plant`] or real
//! [`Hardware`]), the transport-free [`PlantCore`] (message validation,
//! ordering, staleness, the watchdog and the safe action), and
//! [`run_plant`], which serves a core over zenoh.
//!
//! **Lockstep**: publish state `k`, wait for the command answering it,
//! hold it for exactly one period (RK4, `substeps` steps of `T/substeps`
//! at `t_k + sT/substeps`, the arithmetic of `shri_plant::Simulation`'s
//! sampled mode), `k ← k + 1`.
//!
//! **Real time**: at tick `k` (wall clock `start + kT`) hold the latched
//! input from the previous tick up to `t_k`, latch the newest valid
//! command, publish state `k`; between ticks, validate commands as they
//! come. The input a command sets takes effect at the next tick.
//!
//! **Watchdog** (both modes, by wall-clock deadline, not liveliness): when
//! running and no valid command came for `deadline`, the safe action is
//! applied at once (real hardware: written at detection; a simulated
//! plant: held from the detection time), the fault is published on status
//! with the measured reaction time, and commands are ignored until an
//! explicit re-arm; after it the node waits for a first command again.
//! Every state published while faulted carries
//! [`FLAG_FAULTED`](crate::msg::FLAG_FAULTED), and the status is published
//! at every change and every [`STATUS_PERIOD`], so the controller sees the
//! fault from either.
//!
//! [`PlantCore`]'s per-period work (decode, checks, hold, encode) allocates
//! nothing; zenoh's `put` copies the encoded bytes into its own buffer.

mod backend;
mod inbox;
mod node;
pub(crate) mod run;

pub use backend::{Backend, Hardware, Real, Simulated};
pub use node::{CommandOutcome, LoopTiming, PlantCore, Rejection};
pub use run::{PlantReport, STATUS_PERIOD, StopFlag, open_session, run_plant};
