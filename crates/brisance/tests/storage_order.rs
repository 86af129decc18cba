//! Results that do not depend on how the particles are stored (issue 23, decision D52):
//! a run whose gas particles and spheres are put in a random storage order after setup,
//! before the first sort, writes the same `energy.csv`, `sensors.csv` and `nodes.csv`
//! byte for byte as the straight run, for a gas case, an air blast on a plate, sand on a
//! plate and a charge buried in sand under a plate (D71); and the sums that the outputs
//! take over the particles (the gas's and the spheres' energies, the front tracker's) are
//! the same bit for bit over any storage order of the same state.

mod sand_support;
use brisance::gas::part::GasPart;
use brisance::sense::FrontTracker;
use brisance::{load_file, load_str, Case, Driver, Overrides};
use sand_support::{write_buried_sand, write_sand_pile, BURIED_CASE};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn overrides(set: &[&str], resolution: Option<f64>) -> Overrides {
    Overrides {
        set: set.iter().map(|s| s.to_string()).collect(),
        resolution,
    }
}

/// A scratch folder, removed when the test ends well and kept for a look when it fails.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn scratch(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!(
        "brisance-storage-order-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    Scratch(d)
}

/// Run `case` into `out`, straight (`shuffle` None) or with the storage shuffled.
fn run_into(case: &Case, out: &Path, shuffle: Option<u64>) -> Driver {
    let mut d = match shuffle {
        None => Driver::open(case, out, false),
        Some(seed) => Driver::open_shuffled(case, out, false, seed),
    }
    .unwrap_or_else(|e| panic!("{e}"));
    d.run(&mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    d
}

/// The straight run and two shuffled ones write the same histories; `files` that every run
/// must have written. Returns the straight run.
fn assert_storage_order_free(name: &str, case: &Case, files: &[&str]) -> Driver {
    let dir = scratch(name);
    let straight = run_into(case, &dir.0.join("straight"), None);
    for seed in [1, 2] {
        let out = dir.0.join(format!("shuffled-{seed}"));
        run_into(case, &out, Some(seed));
        for f in files {
            let a = std::fs::read(dir.0.join("straight").join(f)).unwrap();
            let b = std::fs::read(out.join(f)).unwrap();
            assert!(a.len() > 200, "{name}: {f} is nearly empty");
            assert!(
                a == b,
                "{name}: {f} differs with the storage shuffled (seed {seed})"
            );
        }
    }
    straight
}

/// The closed vessel, small and short: 20,000 explosive and about 1,000 air particles
/// (stored shuffled: the air; the explosive waits for the burn in its queue), through the
/// burn and the first reflection from the wall.
#[test]
fn gas_case_is_independent_of_storage_order() {
    let case = load_file(
        &root().join("examples/closed_vessel_tnt.toml"),
        &overrides(
            &[
                "charges.0.n_particles=20000",
                "run.end_time=20e-6",
                "output.vtk=false",
            ],
            None,
        ),
    )
    .unwrap();
    let d = assert_storage_order_free("vessel", &case, &["energy.csv", "sensors.csv"]);
    let g = &d.sim.gas().state;
    assert!(g.collisions > 10_000 && g.released_energy > 0.0);
}

/// The 150 mm air blast at a tenth of its resolution, with an 8 x 8 window, for 0.12 ms:
/// the blast has reached the plate and particles have left through the free faces.
#[test]
fn air_blast_is_independent_of_storage_order() {
    let case = load_file(
        &root().join("examples/airblast_al6xn_150mm.toml"),
        &overrides(
            &[
                "shells.0.plate.elements=[8, 8]",
                "run.end_time=0.12e-3",
                "run.particle_end_time=0",
                "output.vtk=false",
            ],
            Some(0.1),
        ),
    )
    .unwrap();
    let d = assert_storage_order_free(
        "airblast",
        &case,
        &["energy.csv", "sensors.csv", "nodes.csv"],
    );
    let g = &d.sim.gas().state;
    assert!(g.removed > 0, "no particle left the domain");
    assert!(
        d.sim.shell(0).impulse[2].abs() > 0.0,
        "the plate took no load"
    );
}

/// 64 spheres on a free plate (as the command line's sand test), in air in a closed box, a
/// small charge above them, for 0.5 ms: the blast has hit the spheres.
const SAND_CASE: &str = r#"
[run]
end_time = "0.5 ms"
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.1]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }
[[charges]]
explosive = "M46"
geometry = { shape = "sphere", center = [0, 0, 0.07], radius = "5 mm" }
n_particles = 4000
[air]
n_particles = 12000
[[shells]]
name = "plate"
thickness = "2 mm"
material = { model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0, min = [-0.04, -0.04], max = [0.04, 0.04], elements = [8, 8] }
[dem]
preset = "sand_dry"
packing = "PILE"
soil = { min = [-0.02, -0.02, 0.002], max = [0.02, 0.02, 0.04] }
radius = "4 mm"
box_walls = false
gravity = [0, 0, -981]
[output]
history_interval = "0.01 ms"
vtk = false
"#;

fn sand_case(dir: &Path) -> Case {
    let pile = write_sand_pile(dir);
    let text = SAND_CASE.replace("PILE", pile.to_str().unwrap());
    load_str(&text, "sand.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn sand_case_is_independent_of_storage_order() {
    let dir = scratch("sand-case");
    let case = sand_case(&dir.0);
    let d = assert_storage_order_free("sand", &case, &["energy.csv", "sensors.csv", "nodes.csv"]);
    let soil = d.sim.soil().unwrap();
    assert!(
        soil.gas_impulse[2] < 0.0,
        "the gas did not push the sand down"
    );
}

/// A charge buried in 100 spheres of wet sand under a plate, to 0.4 ms: the products hit
/// spheres several times a step, and a particle is cooled for the cross terms of two
/// spheres' hits in one step, which goes sphere by sphere in the order of their ids.
#[test]
fn buried_charge_is_independent_of_storage_order() {
    let dir = scratch("buried-sand");
    std::fs::create_dir_all(&dir.0).unwrap();
    write_buried_sand(&dir.0);
    let sand = dir.0.join("sand.csv");
    let text = BURIED_CASE
        .replace("\"sand.csv\"", &format!("{:?}", sand.to_str().unwrap()))
        .replace("end_time = \"0.8 ms\"", "end_time = \"0.4 ms\"");
    let case =
        load_str(&text, "buried.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let d = assert_storage_order_free("buried", &case, &["energy.csv", "sensors.csv", "nodes.csv"]);
    let j = d.sim.soil().unwrap().gas_impulse;
    assert!(
        j.iter().map(|c| c * c).sum::<f64>() > 0.0,
        "the products did not load the sand"
    );
}

/// The energies of the gas and the spheres and the front tracker's reading, over the
/// state of a run part-way and over the same state stored in another order: the same bits.
#[test]
fn sums_over_particles_do_not_depend_on_their_order() {
    let dir = scratch("sums");
    let case = sand_case(&dir.0);
    let mut d = Driver::new(&case).unwrap();
    d.start().unwrap();
    while d.sim.t() < 0.1e-3 {
        d.step().unwrap();
    }
    let species = d.sim.model.species.clone();
    let gas = d.sim.gas().clone();
    let soil = d.sim.soil().unwrap().clone();
    assert!(
        gas.state.particles.len() > 8192,
        "a single chunk of particles: {}",
        gas.state.particles.len()
    );
    let bits = |(t, s): (Vec<f64>, Vec<f64>)| -> Vec<u64> {
        t.iter().chain(&s).map(|x| x.to_bits()).collect()
    };
    let want = bits(gas.energies(&species));
    let dem_want = soil.part.energies();
    let m = &d.sim.model;
    let air = species.iter().position(|s| s.is_air).unwrap() as u8;
    let volume: f64 = (0..3).map(|k| m.domain_hi[k] - m.domain_lo[k]).product();
    let front = FrontTracker::new(
        [0.0, 0.0, 0.07],
        2e-3,
        1.5,
        1e5,
        air,
        12_000.0 / volume,
        m.domain_lo,
        m.domain_hi,
        [false; 6],
    );
    let read = |g: &GasPart| {
        let r = front.measure(&g.state.particles, &[], &species, 1e-5);
        [
            r.radius,
            r.peak_air_density,
            r.peak_air_density_radius,
            r.peak_air_pressure,
            r.he_99_radius,
        ]
        .map(f64::to_bits)
    };
    let front_want = read(&gas);
    assert!(f64::from_bits(front_want[0]) > 0.0, "no front");
    for seed in [3, 4] {
        let mut g = gas.clone();
        g.shuffle_storage(seed);
        assert_ne!(g.state.particles.id, gas.state.particles.id);
        assert_eq!(
            bits(g.energies(&species)),
            want,
            "gas energies, seed {seed}"
        );
        assert_eq!(read(&g), front_want, "front tracker, seed {seed}");
        let mut s = soil.clone();
        s.shuffle_storage(seed);
        assert_eq!(s.part.energies(), dem_want, "sphere energies, seed {seed}");
    }
}
