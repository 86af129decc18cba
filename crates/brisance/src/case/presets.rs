//! Explosive and air presets, each with its source.

pub struct ExplosivePreset {
    pub name: &'static str,
    /// kg/m^3
    pub density: f64,
    /// Detonation energy per unit initial volume, J/m^3.
    pub energy_density: f64,
    /// Heat-capacity ratio of the products, 1 + omega of the JWL set.
    pub gamma: f64,
    /// m/s
    pub detonation_velocity: f64,
    /// Dimensionless co-volume at the initial density.
    pub co_volume: f64,
    pub source: &'static str,
}

pub const EXPLOSIVES: &[ExplosivePreset] = &[
    ExplosivePreset {
        name: "TNT",
        density: 1630.0,
        energy_density: 7.0e9,
        gamma: 1.30,
        detonation_velocity: 6930.0,
        co_volume: 0.6,
        source: "LLNL JWL set (Dobratz & Crawford 1985, LLNL Explosives Handbook): rho0, D, E0, \
                 gamma = 1 + omega = 1.30; co-volume 0.6 assumed from the seed paper's C-4 and m/46 \
                 values (Teng 2016 gives none for TNT)",
    },
    ExplosivePreset {
        name: "C4",
        density: 1601.0,
        energy_density: 8.7e9,
        gamma: 1.32,
        detonation_velocity: 8190.0,
        co_volume: 0.6,
        source: "Teng 2016, Table 3 (PBM parameters of C-4, from the JWL set of its Table 2)",
    },
    ExplosivePreset {
        name: "M46",
        density: 1500.0,
        energy_density: 7.05e9,
        gamma: 1.29,
        detonation_velocity: 7680.0,
        co_volume: 0.6,
        source: "Teng 2016, Table 5 (PBM parameters of Swedish m/46)",
    },
];

pub fn explosive(name: &str) -> Option<&'static ExplosivePreset> {
    EXPLOSIVES
        .iter()
        .find(|p| p.name.eq_ignore_ascii_case(name))
}

/// Air: e0 = 0.25 MJ/m^3 and gamma = 1.4 as in the seed paper's ALE model (p0 = 0.1 MPa);
/// density 1.2 kg/m^3 (standard sea-level air). The seed's particle counts imply 1.275 kg/m^3,
/// which the validation examples set explicitly.
pub struct AirPreset {
    pub density: f64,
    pub energy_density: f64,
    pub gamma: f64,
    pub source: &'static str,
}

pub const AIR: AirPreset = AirPreset {
    density: 1.2,
    energy_density: 0.25e6,
    gamma: 1.4,
    source: "Teng 2016 (ALE air: e0 = 0.25 MJ/m^3, gamma = 1.4); density 1.2 kg/m^3 standard air",
};
