//! A lockstep remote run over loopback is bit-identical to
//! `shri_plant::Simulation`'s sampled mode on the same systems.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use std::time::Duration;

use shri_bridge_zenoh::bench::{PidController, Sines, UnitMasses};
use shri_bridge_zenoh::{
    ControllerCore, ControllerOptions, LoopMode, PlantConfig, PlantCore, Simulated, run_controller,
    run_plant,
};
use shri_plant::{Mode, SimConfig, Simulation};

#[test]
fn lockstep_run_matches_the_local_sampled_simulation() {
    let n = 2;
    let (period, substeps, duration) = (1e-3, 3, 1.5);
    let plant = UnitMasses { n, stiffness: 2.0 };
    let ctrl = PidController {
        n,
        kp: 30.0,
        kd: 9.0,
        ki: 5.0,
    };
    let x0 = vec![0.3, -0.2, 0.0, 0.1];

    // local reference
    let mut sim = Simulation::new(
        plant,
        ctrl,
        Sines { n },
        SimConfig {
            duration,
            mode: Mode::Sampled { period, substeps },
            x0: x0.clone(),
            xi0: vec![0.0; n],
            noise: None,
            state_names: None,
            input_names: None,
        },
    )
    .unwrap();
    sim.run().unwrap();
    let local = sim.trace();

    // remote
    let (sa, sb, keys, _) = common::pair("lockstep");
    let mut cfg = PlantConfig::new(LoopMode::Lockstep, period, substeps);
    cfg.duration = Some(duration);
    cfg.deadline = Some(5.0);
    let mut pcore = PlantCore::new(Simulated::new(plant, x0, substeps).unwrap(), cfg).unwrap();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let report = std::thread::scope(|s| {
        let keys_c = keys.clone();
        let sb = &sb;
        let rows = &mut rows;
        let c = s.spawn(move || {
            let core =
                ControllerCore::new(ctrl, Sines { n }, vec![0.0; n], period, 2 * n, 2 * n).unwrap();
            let opts = ControllerOptions {
                plant_timeout: Duration::from_secs(10),
                ..ControllerOptions::default()
            };
            run_controller(
                sb,
                &keys_c,
                core,
                opts,
                None,
                &mut |r| {
                    let mut row = vec![r.t];
                    row.extend_from_slice(r.telemetry);
                    row.extend_from_slice(r.u);
                    row.extend_from_slice(&r.r.pos);
                    rows.push(row);
                },
                None,
            )
            .1
        });
        let p = run_plant(&sa, &keys, &mut pcore, None);
        (p, c.join().unwrap())
    });
    let (plant_report, ctrl_report) = report;
    let plant_report = plant_report.unwrap();
    let ctrl_report = ctrl_report.unwrap();
    assert!(ctrl_report.finished);
    let c = plant_report.status.counters;
    // a retry that crosses the late answer makes that answer stale (counted)
    assert_eq!(c.rejected() - c.rejected_stale, 0, "{c:?}");
    assert!(c.rejected_stale <= c.retries, "{c:?}");
    assert_eq!(rows.len(), local.n_rows(), "rows");
    let mut max_diff = 0.0f64;
    for (k, row) in rows.iter().enumerate() {
        let l = local.row(k);
        assert_eq!(row.len(), l.len());
        for (a, b) in row.iter().zip(l) {
            max_diff = max_diff.max((a - b).abs());
        }
    }
    eprintln!(
        "lockstep vs local sampled: {} rows, max |diff| = {max_diff:e}",
        rows.len()
    );
    assert_eq!(max_diff, 0.0, "bit-identical");
}
