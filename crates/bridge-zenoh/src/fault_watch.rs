//! The controller node's view of the plant's fault state
//! ([`run_controller`](crate::run_controller)'s bookkeeping): which status
//! and state messages mean a new fault or a re-arm.

use shri_core::{Controller, ReferenceSource};

use crate::ControllerOptions;
use crate::controller::ControllerCore;
use crate::error::Error;
use crate::msg::{self, FaultInfo, NodeState};

/// The controller's view of the plant's fault state. Messages of the two
/// keys arrive in no guaranteed order, so they are ordered by the plant's
/// own counts: its fault and re-arm counters, and the number of states it
/// had published when it sent a status (= the `seq` of its last state).
#[derive(Debug, Default)]
pub(crate) struct FaultWatch {
    /// The plant is faulted: no commands, `ξ` frozen.
    pub(crate) faulted: bool,
    /// The current (or last) fault's cause, from the plant's status.
    pub(crate) last: Option<FaultInfo>,
    /// The plant's fault count already handled.
    pub(crate) faults_seen: u64,
    /// The plant's re-arm count already handled.
    pub(crate) rearms_seen: u64,
    /// States up to this `seq` were published before the fault.
    pub(crate) fault_seq: u64,
    /// States up to this `seq` were published before the last re-arm.
    pub(crate) rearm_seq: u64,
}

impl FaultWatch {
    /// A plant status: a fault the plant counted after the last one handled
    /// enters the faulted state; a re-arm it counted after that ends it; a
    /// run that ended faulted stops the controller.
    pub(crate) fn on_status<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        st: &msg::Status,
        opts: ControllerOptions,
    ) -> Result<(), Error> {
        let c = &st.counters;
        if !self.faulted && st.state == NodeState::Faulted && c.faults > self.faults_seen {
            self.faults_seen = c.faults;
            self.rearms_seen = c.rearms;
            let step = st.fault.map_or(0, |f| f.step);
            return self.enter(core, step, st.fault, c.states_published, opts);
        }
        if self.faulted && st.state == NodeState::Faulted {
            // the fault already entered (e.g. from a flagged state first)
            self.faults_seen = self.faults_seen.max(c.faults);
            if self.last.is_none() {
                self.last = st.fault;
            }
        }
        if self.faulted && c.rearms > self.rearms_seen && st.state != NodeState::Faulted {
            self.rearms_seen = c.rearms;
            self.rearmed(core, c.states_published);
        }
        if self.faulted && st.state == NodeState::Finished {
            return Err(Error::PlantFaulted {
                step: st.fault.map_or(0, |f| f.step),
                fault: st.fault.or(self.last),
            });
        }
        Ok(())
    }

    pub(crate) fn enter<C: Controller, R: ReferenceSource>(
        &mut self,
        core: &mut ControllerCore<C, R>,
        step: u64,
        fault: Option<FaultInfo>,
        fault_seq: u64,
        opts: ControllerOptions,
    ) -> Result<(), Error> {
        core.freeze();
        core.counters.plant_faults += 1;
        self.faulted = true;
        self.last = fault;
        match &fault {
            Some(f) => tracing::warn!(
                step,
                cause = %f,
                "plant faulted: commands stopped, controller state frozen"
            ),
            None => tracing::warn!(
                step,
                "plant faulted (cause not received): commands stopped, controller state frozen"
            ),
        }
        self.fault_seq = self.fault_seq.max(fault_seq);
        if opts.wait_rearm {
            Ok(())
        } else {
            Err(Error::PlantFaulted { step, fault })
        }
    }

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
}
