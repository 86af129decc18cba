//! The energy ledger: every part's energy terms as the columns of `energy.csv`, with their
//! roles, and the residual that says whether the run still conserves energy (the driver
//! stops a run above its tolerance).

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

pub fn term(name: impl Into<String>, value: f64, role: Role) -> EnergyTerm {
    EnergyTerm {
        name: name.into(),
        value,
        role,
    }
}

/// The ledger residual of the terms, relative to the initial plus supplied energy:
/// stored + taken out - brought in - initial.
pub fn residual(terms: &[EnergyTerm], initial: f64) -> f64 {
    let sum = |r: Role| {
        terms
            .iter()
            .filter(|t| t.role == r)
            .fold(0.0, |a, t| a + t.value)
    };
    let stored = sum(Role::Stored);
    let sinks = sum(Role::Sink);
    let reference = initial + sum(Role::Source);
    if reference > 0.0 {
        (stored + sinks - reference) / reference
    } else {
        0.0
    }
}
