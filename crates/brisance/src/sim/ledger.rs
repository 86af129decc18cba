//! The energy ledger of a simulation: every part's energy terms as the columns of
//! `energy.csv`, with their roles, and the residual that says whether the run still
//! conserves energy (the driver stops a run above its tolerance).

use super::Sim;

/// Relative energy-ledger residual beyond which a gas-only run is declared unstable. The
/// exchange rules and rigid rebounds conserve energy exactly, so anything above round-off
/// is a defect.
pub const LEDGER_TOLERANCE: f64 = 1e-8;
/// The same with shell parts, whose explicit integration and whose gas loads (applied one
/// gas step after the impacts) balance energy only to first order in the step.
pub const COUPLED_LEDGER_TOLERANCE: f64 = 1e-2;

/// How a term of the energy ledger counts: energy held by a part, energy brought in
/// (detonation, inflow, work of prescribed loads), energy taken out (outflow, dissipation),
/// or a breakdown shown for information only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Stored,
    Source,
    Sink,
    Detail,
}

/// One column of `energy.csv`: names and values come from the same code, so that no list
/// of columns is written twice.
#[derive(Debug, Clone)]
pub struct EnergyTerm {
    pub name: String,
    pub value: f64,
    pub role: Role,
}

fn term(name: impl Into<String>, value: f64, role: Role) -> EnergyTerm {
    EnergyTerm {
        name: name.into(),
        value,
        role,
    }
}

impl Sim {
    /// The named energy terms of every part, in column order.
    pub fn energy_terms(&self) -> Vec<EnergyTerm> {
        let species = &self.model.species;
        let g = &self.gas.state;
        let (et, es) = self.gas.energies(species);
        let ttot: f64 = et.iter().sum();
        let stot: f64 = es.iter().sum();
        let mut v = vec![
            term("translational_J", ttot, Role::Detail),
            term("spin_J", stot, Role::Detail),
            term("total_J", ttot + stot, Role::Stored),
        ];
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
        if !self.model.inflows.is_empty() {
            v.push(term("inflow_J", g.inflow_energy, Role::Source));
        }
        if !self.shells.is_empty() {
            v.push(term("to_shells_J", g.work_on_shells, Role::Detail));
            v.push(term("dropped_J", g.dropped_energy, Role::Sink));
        }
        if let Some(d) = &self.dem {
            let e = d.part.energies();
            v.push(term("to_spheres_J", g.work_on_spheres, Role::Detail));
            // the same exchange as the spheres book it, with the gas's impulses of the last
            // step still to be given as kicks: the difference is the coupling error
            v.push(term("dem_external_work_J", e.external_work, Role::Detail));
            v.push(term("dem_pending_kick_J", e.pending_kick, Role::Stored));
            v.push(term("dem_translational_J", e.translational, Role::Stored));
            v.push(term("dem_rotational_J", e.rotational, Role::Stored));
            v.push(term("dem_spring_J", e.spring, Role::Stored));
            v.push(term(
                "dem_gravity_potential_J",
                e.gravity_potential,
                Role::Stored,
            ));
            v.push(term("dem_damping_J", e.damping, Role::Sink));
            v.push(term("dem_friction_J", e.friction, Role::Sink));
            v.push(term("dem_rolling_J", e.rolling, Role::Sink));
            v.push(term("dem_cohesion_J", e.cohesion, Role::Sink));
            // what the velocity-Verlet kicks give beyond the forces' trapezoidal work, and
            // what a change of tangential stiffness adds to the springs: not work of a force
            v.push(term("dem_verlet_J", e.verlet, Role::Source));
            v.push(term(
                "dem_stiffness_change_J",
                e.stiffness_change,
                Role::Source,
            ));
            v.push(term("dem_on_surfaces_J", e.surface_work, Role::Detail));
        }
        for b in &self.shells {
            let e = b.part.energies();
            let n = &b.name;
            v.push(term(format!("{n}_kinetic_J"), e.kinetic, Role::Stored));
            v.push(term(format!("{n}_internal_J"), e.internal, Role::Stored));
            v.push(term(
                format!("{n}_plastic_work_J"),
                e.plastic_work,
                Role::Detail,
            ));
            v.push(term(format!("{n}_hourglass_J"), e.hourglass, Role::Stored));
            v.push(term(format!("{n}_damping_J"), e.damping, Role::Sink));
            if b.impulse_decay_time > 0.0 {
                v.push(term(
                    format!("{n}_load_reservoir_J"),
                    b.reservoir_energy(),
                    Role::Stored,
                ));
            }
            v.push(term(
                format!("{n}_load_work_J"),
                b.prescribed_work,
                Role::Source,
            ));
        }
        v
    }

    /// The ledger residual of the terms, relative to the initial plus supplied energy:
    /// stored + taken out - brought in - initial.
    pub fn ledger_residual(&self, terms: &[EnergyTerm]) -> f64 {
        let sum = |r: Role| {
            terms
                .iter()
                .filter(|t| t.role == r)
                .fold(0.0, |a, t| a + t.value)
        };
        let stored = sum(Role::Stored);
        let sinks = sum(Role::Sink);
        let initial = self
            .shells
            .iter()
            .fold(self.gas.state.initial_energy, |a, b| a + b.initial_energy)
            + self.dem.as_ref().map_or(0.0, |d| d.initial_energy);
        let reference = initial + sum(Role::Source);
        if reference > 0.0 {
            (stored + sinks - reference) / reference
        } else {
            0.0
        }
    }

    pub fn ledger_tolerance(&self) -> f64 {
        if self.shells.is_empty() && self.dem.is_none() {
            LEDGER_TOLERANCE
        } else {
            COUPLED_LEDGER_TOLERANCE
        }
    }
}
