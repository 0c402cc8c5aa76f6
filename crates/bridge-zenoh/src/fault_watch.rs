//! The controller node's view of the plant's fault state
//! ([`run_controller`](crate::run_controller)'s bookkeeping): which status
//! and state messages mean a new fault or a re-arm.
//!
//! The status and state keys' messages arrive in no guaranteed order
//! (different publishers and priorities; within one key they stay in
//! order). They are ordered by the plant's own counts: its fault and
//! re-arm counters, and `states_published` in each status, the `seq` of
//! the last state published before it. A status is taken as news only if
//! it is newer than what the states already said:
//!
//! * a fault: a `Faulted` status with more faults than handled, published
//!   after the last re-arm seen (`states_published ≥ rearm_seq`);
//! * its cause: a `Faulted` status published after the fault
//!   (`states_published ≥ fault_seq`);
//! * a re-arm: an `Armed`/`Running` status with more re-arms than handled,
//!   published after the fault.
//!
//! Faults and re-arms seen on states (the flag appearing, or disappearing)
//! count one each, so the counters stay in step with the plant's.

use shri_core::{Controller, ReferenceSource};

use crate::controller::ControllerCore;
use crate::msg::{self, FaultInfo, NodeState};

/// The controller's view of the plant's fault state.
#[derive(Debug, Default)]
pub(crate) struct FaultWatch {
    /// The plant is faulted: no commands, `ξ` frozen.
    pub(crate) faulted: bool,
    /// The current (or last) fault's cause, from the plant's status.
    pub(crate) last: Option<FaultInfo>,
    /// A `Finished` status came while not faulted: the run is over.
    pub(crate) plant_finished: bool,
    /// The first status has set the counts.
    seeded: bool,
    /// The plant's fault count already handled.
    faults_seen: u64,
    /// The plant's re-arm count already handled.
    rearms_seen: u64,
    /// States up to this `seq` were published before the current fault.
    pub(crate) fault_seq: u64,
    /// States up to this `seq` were published before the last re-arm.
    pub(crate) rearm_seq: u64,
}

/// What a status meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum News {
    /// Nothing new.
    None,
    /// A new fault (entered).
    Fault,
    /// The plant ended its run while faulted.
    EndedFaulted,
}

impl FaultWatch {
    /// A plant status (see the module docs for what counts as news).
    pub(crate) fn on_status<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        st: &msg::Status,
        lockstep: bool,
    ) -> News {
        let c = &st.counters;
        let published = c.states_published;
        if !self.seeded {
            self.seeded = true;
            if st.state != NodeState::Faulted {
                // what happened before this controller came is not news
                self.faults_seen = c.faults;
                self.rearms_seen = c.rearms;
            }
        }
        match st.state {
            NodeState::Faulted if self.faulted => {
                if published >= self.fault_seq {
                    self.faults_seen = self.faults_seen.max(c.faults);
                    self.last = st.fault.or(self.last);
                }
                News::None
            }
            NodeState::Faulted => {
                if c.faults > self.faults_seen && published >= self.rearm_seq {
                    self.faults_seen = c.faults;
                    self.rearms_seen = c.rearms;
                    self.enter(core, st.fault, published, lockstep);
                    News::Fault
                } else {
                    News::None
                }
            }
            NodeState::Armed | NodeState::Running => {
                if self.faulted && c.rearms > self.rearms_seen && published >= self.fault_seq {
                    self.rearms_seen = c.rearms;
                    self.faults_seen = self.faults_seen.max(c.faults);
                    self.rearmed(core, published);
                }
                News::None
            }
            NodeState::Finished => {
                if self.faulted {
                    self.last = st.fault.or(self.last);
                    News::EndedFaulted
                } else {
                    self.plant_finished = true;
                    News::None
                }
            }
        }
    }

    /// A flagged state `seq` while not faulted: the fault, seen before its
    /// status.
    pub(crate) fn fault_on_state<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        seq: u64,
        lockstep: bool,
    ) {
        self.faults_seen += 1;
        self.enter(core, None, seq.saturating_sub(1), lockstep);
    }

    /// Whether `st` carries the cause of the fault first seen on state
    /// `flagged_seq` (a `Faulted` status published after the state before
    /// it); records it.
    pub(crate) fn cause_from(&mut self, st: &msg::Status, flagged_seq: u64) -> bool {
        if st.state == NodeState::Faulted && st.counters.states_published + 1 >= flagged_seq {
            self.faults_seen = self.faults_seen.max(st.counters.faults);
            self.rearms_seen = self.rearms_seen.max(st.counters.rearms);
            self.last = st.fault;
            return st.fault.is_some();
        }
        false
    }

    /// Enters the faulted state: no commands; in real time `ξ` frozen (the
    /// update pending from the last healthy step dropped). In lockstep the
    /// plant holds still while faulted and, once re-armed, applies the
    /// command of that step for its period: the pending update is kept,
    /// and the run stays the local one's.
    fn enter<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        fault: Option<FaultInfo>,
        fault_seq: u64,
        lockstep: bool,
    ) {
        if !lockstep {
            core.freeze();
        }
        core.counters.plant_faults += 1;
        self.faulted = true;
        self.last = fault;
        self.fault_seq = self.fault_seq.max(fault_seq);
        match &fault {
            Some(f) => tracing::warn!(
                cause = %f,
                faults_seen = core.counters.plant_faults,
                "plant fault seen: commands stopped, controller state frozen"
            ),
            None => tracing::warn!(
                faults_seen = core.counters.plant_faults,
                "plant fault seen (on its state; the cause follows): commands stopped, \
                 controller state frozen"
            ),
        }
    }

    /// The plant was re-armed (its status, or `seq`, a state published
    /// after the fault without the flag).
    pub(crate) fn rearmed<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        rearm_seq: u64,
    ) {
        self.faulted = false;
        self.rearm_seq = self.rearm_seq.max(rearm_seq);
        core.counters.plant_rearms += 1;
        tracing::info!(
            rearms = core.counters.plant_rearms,
            "plant re-armed: commanding again from the frozen state"
        );
    }

    /// [`rearmed`](Self::rearmed) seen on a state: one re-arm.
    pub(crate) fn rearmed_on_state<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        seq: u64,
    ) {
        self.rearms_seen += 1;
        self.rearmed(core, seq);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{PidController, Sines};
    use crate::msg::{Counters, FaultKind, Status};

    fn core() -> ControllerCore<PidController, Sines> {
        ControllerCore::new(
            PidController {
                n: 1,
                kp: 1.0,
                kd: 1.0,
                ki: 0.0,
            },
            Sines { n: 1 },
            vec![0.0],
            1e-3,
            2,
            2,
        )
        .unwrap_or_else(|e| panic!("{e}"))
    }

    fn status(state: NodeState, faults: u64, rearms: u64, published: u64) -> Status {
        Status {
            state,
            fault: (faults > 0).then_some(FaultInfo {
                kind: FaultKind::Deadline,
                step: faults * 100,
                t: 0.1 * faults as f64,
                since_last_command_ns: 0,
            }),
            counters: Counters {
                faults,
                rearms,
                states_published: published,
                ..Counters::default()
            },
        }
    }

    #[test]
    fn a_fault_its_periodic_repeats_and_the_rearm_count_once() {
        let (mut w, mut c) = (FaultWatch::default(), core());
        use NodeState::*;
        assert_eq!(
            w.on_status(&mut c, &status(Running, 0, 0, 10), false),
            News::None
        );
        assert_eq!(
            w.on_status(&mut c, &status(Faulted, 1, 0, 12), false),
            News::Fault
        );
        // the periodic status of the same fault
        assert_eq!(
            w.on_status(&mut c, &status(Faulted, 1, 0, 20), false),
            News::None
        );
        assert_eq!(
            w.on_status(&mut c, &status(Armed, 1, 1, 25), false),
            News::None
        );
        assert!(!w.faulted);
        // a Faulted status published before the re-arm, late
        assert_eq!(
            w.on_status(&mut c, &status(Faulted, 1, 0, 24), false),
            News::None
        );
        assert!(!w.faulted);
        assert_eq!((c.counters.plant_faults, c.counters.plant_rearms), (1, 1));
    }

    #[test]
    fn a_stale_running_status_is_not_a_rearm() {
        let (mut w, mut c) = (FaultWatch::default(), core());
        use NodeState::*;
        w.on_status(&mut c, &status(Running, 0, 0, 10), false);
        w.on_status(&mut c, &status(Faulted, 1, 0, 12), false);
        // published before the fault (same re-arm count), delivered after
        w.on_status(&mut c, &status(Running, 0, 0, 12), false);
        assert!(w.faulted);
    }

    #[test]
    fn a_fault_seen_on_a_state_then_its_status_and_a_rearm_on_a_state() {
        let (mut w, mut c) = (FaultWatch::default(), core());
        use NodeState::*;
        w.on_status(&mut c, &status(Running, 2, 2, 10), false);
        // the flagged state 31 arrives first
        w.fault_on_state(&mut c, 31, false);
        assert!(w.faulted && w.last.is_none());
        // an old status of an earlier fault (published before state 30) is
        // not the cause
        assert!(!w.cause_from(&status(Faulted, 2, 1, 20), 31));
        assert!(w.cause_from(&status(Faulted, 3, 2, 30), 31));
        assert_eq!(w.last.map(|f| f.step), Some(300));
        // re-armed, seen on an unflagged state 50
        w.rearmed_on_state(&mut c, 50);
        assert!(!w.faulted);
        // the fault's periodic status, delivered late: not a new fault
        assert_eq!(
            w.on_status(&mut c, &status(Faulted, 3, 2, 45), false),
            News::None
        );
        // nor the re-arm's status
        assert_eq!(
            w.on_status(&mut c, &status(Armed, 3, 3, 50), false),
            News::None
        );
        assert!(!w.faulted);
        // a real new fault
        assert_eq!(
            w.on_status(&mut c, &status(Faulted, 4, 3, 60), false),
            News::Fault
        );
        assert_eq!((c.counters.plant_faults, c.counters.plant_rearms), (2, 1));
    }

    #[test]
    fn faults_before_the_controller_came_are_not_news_and_the_end_is() {
        let (mut w, mut c) = (FaultWatch::default(), core());
        use NodeState::*;
        assert_eq!(
            w.on_status(&mut c, &status(Armed, 5, 5, 100), false),
            News::None
        );
        assert!(!w.faulted);
        assert_eq!(
            w.on_status(&mut c, &status(Faulted, 6, 5, 110), false),
            News::Fault
        );
        assert_eq!(
            w.on_status(&mut c, &status(Finished, 6, 5, 200), false),
            News::EndedFaulted
        );
        let (mut w2, mut c2) = (FaultWatch::default(), core());
        w2.on_status(&mut c2, &status(Finished, 0, 0, 200), false);
        assert!(w2.plant_finished);
    }

    #[test]
    fn lockstep_keeps_the_pending_update() {
        let (mut w, mut c) = (FaultWatch::default(), core());
        c.set_pending_for_test(Some(3));
        w.on_status(&mut c, &status(NodeState::Faulted, 1, 0, 4), true);
        assert_eq!(c.pending_for_test(), Some(3));
        let (mut w, mut c) = (FaultWatch::default(), core());
        c.set_pending_for_test(Some(3));
        w.on_status(&mut c, &status(NodeState::Faulted, 1, 0, 4), false);
        assert_eq!(c.pending_for_test(), None);
    }
}
