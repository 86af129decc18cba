//! The gas as a part: its ledger terms, its summary fields and its snapshot. Its stages
//! (detonate, drift, inject, sort, collide) are in `crate::gas::part`; the schedule calls
//! them, because the gas step is the step that the other parts sub-cycle in.

use super::ledger::{term, EnergyTerm, Role, LEDGER_TOLERANCE};
use super::Part;
use crate::gas::part::GasPart;
use crate::model::Model;
use crate::parallel::{Comm, Serial};
use serde_json::{json, Map, Value};
use std::io::{self, Write};

fn per_second(count: u64, wall: f64) -> f64 {
    if wall > 0.0 {
        count as f64 / wall
    } else {
        0.0
    }
}

impl Part for GasPart {
    fn name(&self) -> &str {
        "gas"
    }

    fn stage(&self) -> &'static str {
        "gas"
    }

    /// The gas step while the gas is active (it leads the schedule: see `leads`).
    fn max_substep(&self, model: &Model) -> f64 {
        if self.is_active(!model.inflows.is_empty()) {
            self.stable_dt(&model.grid)
        } else {
            f64::INFINITY
        }
    }

    fn leads(&self, model: &Model) -> bool {
        self.is_active(!model.inflows.is_empty())
    }

    fn energy_terms(&self, model: &Model, v: &mut Vec<EnergyTerm>) {
        self.energy_terms_on(model, &Serial::default(), v)
    }

    fn initial_energy(&self) -> f64 {
        self.state.initial_energy
    }

    fn ledger_tolerance(&self) -> f64 {
        LEDGER_TOLERANCE
    }

    fn summary(&self, model: &Model, doc: &mut Map<String, Value>, _stage: f64, wall: f64) {
        let s = &self.state;
        let d = &model.derived;
        let fields = [
            ("particle_steps", json!(s.particle_steps)),
            (
                "particle_steps_per_s",
                json!(per_second(s.particle_steps, wall)),
            ),
            ("collisions", json!(s.collisions)),
            ("collision_virial_J", json!(s.collision_virial)),
            ("candidates", json!(s.candidates)),
            ("saturated_candidates", json!(s.saturated)),
            ("collisions_per_s", json!(per_second(s.collisions, wall))),
            ("particles_final", json!(s.particles.len())),
            ("particles_removed", json!(s.removed)),
            ("explosive_particles", json!(d.n_explosive)),
            ("air_particles", json!(d.n_air)),
            ("particle_mass_kg", json!(d.particle_mass_kg)),
            ("cell_size_m", json!(d.cell_size_m)),
            ("particles_injected", json!(s.injected)),
        ];
        for (k, v) in fields {
            doc.insert(k.into(), v);
        }
    }

    fn snapshot_name(&self) -> Option<&str> {
        Some("particles")
    }

    fn write_snapshot(&self, model: &Model, t: f64, w: &mut dyn Write) -> io::Result<()> {
        crate::vtk::write_particles(w, &model.species, &self.state, t)
    }

    fn end_blast(&mut self, model: &Model, _t_end: f64) -> f64 {
        self.clear(&model.species, &Serial::default());
        self.ended = true;
        0.0
    }
}

impl GasPart {
    /// The gas's energy terms, its energies summed over the ranks of `comm`.
    pub fn energy_terms_on(&self, model: &Model, comm: &dyn Comm, v: &mut Vec<EnergyTerm>) {
        let species = &model.species;
        let g = &self.state;
        let (et, es) = self.energies_on(species, comm);
        let ttot: f64 = et.iter().sum();
        let stot: f64 = es.iter().sum();
        v.push(term("translational_J", ttot, Role::Detail));
        v.push(term("spin_J", stot, Role::Detail));
        v.push(term("total_J", ttot + stot, Role::Stored));
        for (k, s) in species.iter().enumerate() {
            v.push(term(
                format!("{}_translational_J", s.name),
                et[k],
                Role::Detail,
            ));
            v.push(term(format!("{}_spin_J", s.name), es[k], Role::Detail));
        }
        v.push(term("outflow_J", g.outflow_energy, Role::Sink));
        v.push(term("released_J", g.released_energy, Role::Source));
        if !model.inflows.is_empty() {
            v.push(term("inflow_J", g.inflow_energy, Role::Source));
        }
        if self.touches_shells {
            v.push(term("to_shells_J", g.work_on_shells, Role::Detail));
            v.push(term("dropped_J", g.dropped_energy, Role::Sink));
        }
        if self.touches_soil {
            v.push(term("to_spheres_J", g.work_on_spheres, Role::Detail));
        }
    }
}
