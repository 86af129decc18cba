//! `brisance info`: the engine's version and threads, and every preset a case can name
//! (explosives, air, shell materials, soils) with its values and sources.

use brisance::dem::{ContactModel, SoilPreset};
use brisance::shell::material::{self, Material};
use std::fmt::Write;

/// `writeln!` into a String, which cannot fail.
macro_rules! wl {
    ($o:expr, $($arg:tt)*) => {
        writeln!($o, $($arg)*).expect("writing to a String")
    };
}

/// Print what `brisance info` shows.
pub fn print_info() {
    print!("{}", info_text());
}

/// The text of `brisance info`.
pub fn info_text() -> String {
    let mut out = String::new();
    let o = &mut out;
    wl!(o, "brisance {}", env!("CARGO_PKG_VERSION"));
    wl!(o, "threads available: {}", rayon::current_num_threads());
    wl!(o, "\nexplosive presets (charges.explosive):");
    for p in brisance::case::presets::EXPLOSIVES {
        wl!(
            o,
            "  {:<4} density {} kg/m^3, energy_density {:.3e} J/m^3, gamma {}, detonation_velocity {} m/s, co_volume {}",
            p.name, p.density, p.energy_density, p.gamma, p.detonation_velocity, p.co_volume
        );
        wl!(o, "       source: {}", p.source);
    }
    let a = &brisance::case::presets::AIR;
    wl!(o, "\nair preset (air.preset = \"air\"):");
    wl!(
        o,
        "  density {} kg/m^3, energy_density {:.3e} J/m^3, gamma {}",
        a.density,
        a.energy_density,
        a.gamma
    );
    wl!(o, "  source: {}", a.source);

    wl!(
        o,
        "\nshell material presets (shells.material = {{ preset = \"NAME\" }}):"
    );
    for name in material::PRESETS {
        let Some((m, source)) = material::preset(name) else {
            continue;
        };
        wl!(o, "  {name}: {}", describe_material(&m));
        wl!(o, "    source: {source}");
    }

    wl!(
        o,
        "\nsoil presets (dem.preset; the laws in the keywords of dem.contact, dem.box_contact \
         and dem.plate_contact):"
    );
    let mut note = None;
    for name in ["sand_dry", "sand_wet"] {
        let Some((p, common)) = brisance::dem::preset(name) else {
            continue;
        };
        soil(o, &p);
        wl!(o, "    source: {}", p.source);
        note = Some(common);
    }
    if let Some(common) = note {
        wl!(o, "  common note: {common}");
    }
    out
}

/// A shell material's constants on one line, in SI units.
fn describe_material(m: &Material) -> String {
    match *m {
        Material::Elastic {
            density,
            youngs_modulus,
            poisson_ratio,
        } => format!(
            "elastic, density {density} kg/m^3, youngs_modulus {youngs_modulus:e} Pa, \
             poisson_ratio {poisson_ratio}"
        ),
        Material::ModifiedJohnsonCook {
            density,
            youngs_modulus,
            poisson_ratio,
            yield_stress,
            hardening_modulus,
            hardening_exponent,
            rate_coefficient,
            reference_strain_rate,
            thermal_exponent,
            room_temperature,
            melting_temperature,
            taylor_quinney,
            heat_capacity,
            adiabatic,
        } => format!(
            "modified_johnson_cook, density {density} kg/m^3, youngs_modulus \
             {youngs_modulus:e} Pa, poisson_ratio {poisson_ratio}, A {yield_stress:e} Pa, \
             B {hardening_modulus:e} Pa, n {hardening_exponent}, C {rate_coefficient}, \
             reference_strain_rate {reference_strain_rate} 1/s, m {thermal_exponent}, \
             room_temperature {room_temperature} K, melting_temperature \
             {melting_temperature} K, taylor_quinney {taylor_quinney}, heat_capacity \
             {heat_capacity} J/(kg K), adiabatic {adiabatic}"
        ),
    }
}

/// A soil preset: grain material, bulk density and its three contact laws.
fn soil(o: &mut String, p: &SoilPreset) {
    let m = &p.material;
    wl!(
        o,
        "  {}: sphere density {} kg/m^3, youngs_modulus {:e} Pa, poisson_ratio {}, \
         bulk_density {} kg/m^3 (a run scales the sphere density to give the soil this bulk \
         density)",
        p.name,
        m.density,
        m.youngs_modulus,
        m.poisson_ratio,
        p.bulk_density
    );
    wl!(o, "    spheres:   {}", describe_law(&p.contact));
    wl!(o, "    box walls: {}", describe_law(&p.box_wall));
    wl!(o, "    plate:     {}", describe_law(&p.plate));
}

/// A contact law in the keywords of the case file (`dem.contact`), every value spelt out.
fn describe_law(law: &ContactModel) -> String {
    law.keywords()
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn info_lists_every_preset_with_its_source() {
        let text = info_text();
        for needle in [
            "explosive presets",
            "TNT",
            "C4",
            "M46",
            "Dobratz",
            "air preset",
            "AL-6XN: modified_johnson_cook, density 8060 kg/m^3",
            "A 4.1e8 Pa, B 1.902e9 Pa, n 0.82",
            "Borvik, Olovsson",
            "Weldox-700E: modified_johnson_cook, density 7850 kg/m^3",
            "A 8.19e8 Pa, B 3.08e8 Pa, n 0.64",
            "Dey, Borvik",
            "sand_dry: sphere density 2700 kg/m^3",
            "bulk_density 1620 kg/m^3",
            "sand_wet: sphere density 3370 kg/m^3",
            "bulk_density 2020 kg/m^3",
            "frics = 0.5",
            "frics = 0.1",
            "fricr = 0.3",
            "angle of repose",
            "common note: NORMK 0.01",
        ] {
            assert!(text.contains(needle), "`{needle}` missing from:\n{text}");
        }
    }
}
