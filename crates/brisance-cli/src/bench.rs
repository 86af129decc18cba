//! `brisance bench gas`: particle-steps and collisions per second of the free-air case at a
//! chosen size, for several thread counts in one run (side by side on the same machine).
//! `brisance bench shell`: element updates per second of a clamped steel plate under a
//! uniform pressure, likewise.
//! `brisance bench dem`: sphere-steps per second of Hertz spheres settling in a box, the case
//! `benches/dem_vs_liggghts.sh` also runs in LIGGGHTS (same data file, same law and step).

use anyhow::{anyhow, Result};
use brisance::shell::{
    generate_plate, preset, ShellPart, DEFAULT_HOURGLASS, DEFAULT_INTEGRATION_POINTS,
};
use brisance::{load_str, Driver, Overrides, Sim};
use clap::Subcommand;
use std::time::Instant;

const FREE_AIR: &str = include_str!("../../../examples/free_air_tnt_15kg.toml");

#[derive(Subcommand)]
pub enum Which {
    /// The 15 kg TNT free-air case scaled to about `particles` gas particles.
    Gas {
        #[arg(long, default_value_t = 1_000_000)]
        particles: u64,
        /// Simulated time to reach before timing (untimed warm-up), s.
        #[arg(long, default_value_t = 0.1e-3)]
        warmup: f64,
        /// Steps timed for each thread count.
        #[arg(long, default_value_t = 20)]
        steps: u64,
        /// Thread counts, comma separated.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        threads: Vec<usize>,
    },
    /// A clamped 5 mm Weldox-700E plate (0.5 m square, about `elements` shells, 5 Gauss
    /// points) under a 20 MPa uniform pressure, deforming plastically.
    Shell {
        #[arg(long, default_value_t = 10_000)]
        elements: usize,
        /// Untimed steps before timing.
        #[arg(long, default_value_t = 200)]
        warmup: u64,
        /// Steps timed for each thread count.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Thread counts, comma separated.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        threads: Vec<usize>,
    },
    /// Hertz spheres (E = 5 MPa, nu = 0.3, restitution 0.5, friction 0.5, tangential
    /// history, Mindlin) settling under gravity onto a floor between four side walls, at a
    /// fixed step; the initial state is a LIGGGHTS data file (`--data`, as
    /// `benches/liggghts/gen.py` writes it) or the same jittered lattice built here.
    Dem {
        /// LIGGGHTS data file (`atom_style granular`: id type diameter density x y z); the
        /// side walls stand at xlo, xhi, ylo, yhi and the floor at z = 0.
        #[arg(long)]
        data: Option<std::path::PathBuf>,
        /// Without `--data`: about this many spheres on gen.py's lattice (side^3).
        #[arg(long, default_value_t = 8000)]
        spheres: usize,
        /// Steps timed for each thread count (each from the initial state).
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// The fixed step, s (used whatever the stable estimate says; that is reported).
        #[arg(long, default_value_t = 1e-5)]
        dt: f64,
        /// Print the mean height every this many steps.
        #[arg(long, default_value_t = 5000)]
        report: u64,
        /// Thread counts, comma separated.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        threads: Vec<usize>,
    },
}

pub fn run(w: Which, comm: Box<dyn brisance::parallel::Comm>) -> Result<()> {
    let (particles, warmup, steps, threads) = match w {
        Which::Gas {
            particles,
            warmup,
            steps,
            threads,
        } => (particles, warmup, steps, threads),
        Which::Shell {
            elements,
            warmup,
            steps,
            threads,
        } => return shell(elements, warmup, steps, &threads),
        Which::Dem {
            data,
            spheres,
            steps,
            dt,
            report,
            threads,
        } => return dem(data.as_deref(), spheres, steps, dt, report, &threads),
    };
    let base = load_str(FREE_AIR, "free_air_tnt_15kg.toml", &Overrides::default())
        .map_err(|e| anyhow!("{e}"))?;
    let sim0 = Sim::new(&base).map_err(|e| anyhow!("{e}"))?;
    let n0 = sim0.model.derived.n_explosive + sim0.model.derived.n_air;
    let f = particles as f64 / n0 as f64;
    let ov = Overrides {
        set: vec!["output.vtk=false".into(), format!("run.end_time={}", 1.0)],
        resolution: Some(f),
    };
    let case = load_str(FREE_AIR, "free_air_tnt_15kg.toml", &ov).map_err(|e| anyhow!("{e}"))?;
    if comm.size() > 1 {
        return gas_on_ranks(&case, comm, warmup, steps, threads[0]);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(*threads.iter().max().unwrap_or(&2))
        .build()?;
    let mut sim = pool
        .install(|| Driver::new(&case))
        .map_err(|e| anyhow!("{e}"))?;
    let n = sim.sim.model.derived.n_explosive + sim.sim.model.derived.n_air;
    println!("bench gas: free-air 15 kg TNT octant, {n} gas particles, warm-up to {warmup:.2e} s");
    let t = Instant::now();
    pool.install(|| -> Result<()> {
        sim.start().map_err(|e| anyhow!("{e}"))?;
        while sim.sim.t() < warmup {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(())
    })?;
    println!(
        "  warm-up: {} steps in {:.1} s, {} particles active",
        sim.sim.step(),
        t.elapsed().as_secs_f64(),
        sim.sim.gas().state.particles.len()
    );
    println!(
        "  {:>7} {:>8} {:>14} {:>14} {:>10}",
        "threads", "steps", "particle-st/s", "collisions/s", "s/step"
    );
    let saved = sim.sim.state.clone();
    let hist = sim.hist.clone();
    for &nt in &threads {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build()?;
        let mut s = pool
            .install(|| Driver::from_state(&case, saved.clone(), hist.clone()))
            .map_err(|e| anyhow!("{e}"))?;
        s.sim.state.clock.stages.reset();
        let (ps0, c0) = (
            s.sim.gas().state.particle_steps,
            s.sim.gas().state.collisions,
        );
        let t = Instant::now();
        pool.install(|| -> Result<()> {
            for _ in 0..steps {
                s.step().map_err(|e| anyhow!("{e}"))?;
            }
            Ok(())
        })?;
        let el = t.elapsed().as_secs_f64();
        let ps = (s.sim.gas().state.particle_steps - ps0) as f64;
        let cs = (s.sim.gas().state.collisions - c0) as f64;
        println!(
            "  {nt:>7} {steps:>8} {:>14.3e} {:>14.3e} {:>10.4}",
            ps / el,
            cs / el,
            el / steps as f64
        );
        println!(
            "          time share: {}",
            time_shares(&s.sim.state.clock.stages)
        );
    }
    Ok(())
}

/// Each stage's share of the timed steps, as "name N%, ...".
fn time_shares(stages: &brisance::sim::Stages) -> String {
    let tot = stages.total();
    let parts: Vec<String> = stages
        .iter()
        .map(|(n, x)| format!("{n} {:.0}%", 100.0 * x / tot))
        .collect();
    parts.join(", ")
}

/// `bench gas` under `mpirun`: the case split among the ranks, each on `threads` threads,
/// warmed up, then `steps` steps timed once (rank 0 prints).
fn gas_on_ranks(
    case: &brisance::Case,
    comm: Box<dyn brisance::parallel::Comm>,
    warmup: f64,
    steps: u64,
    threads: usize,
) -> Result<()> {
    let ranks = comm.size();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let mut d = pool
        .install(|| Driver::new_on(case, comm))
        .map_err(|e| anyhow!("{e}"))?;
    let root = d.sim.rank() == 0;
    let n = d.sim.model.derived.n_explosive + d.sim.model.derived.n_air;
    if root {
        println!("bench gas: free-air 15 kg TNT octant, {n} gas particles, {ranks} ranks of {threads} threads, warm-up to {warmup:.2e} s");
    }
    pool.install(|| -> Result<()> {
        d.start().map_err(|e| anyhow!("{e}"))?;
        while d.sim.t() < warmup {
            d.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(())
    })?;
    d.sim.state.clock.stages.reset();
    let (ps0, c0) = (
        d.sim.gas().state.particle_steps,
        d.sim.gas().state.collisions,
    );
    let sent = d.sim.comm().stats();
    let t = Instant::now();
    pool.install(|| -> Result<()> {
        for _ in 0..steps {
            d.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(())
    })?;
    let el = t.elapsed().as_secs_f64();
    let sent = d.sim.comm().stats() - sent;
    let local = d.sim.gas().state.particles.len();
    let per_rank: Vec<(f64, usize, u64)> =
        brisance::parallel::gather_all(d.sim.comm(), &(el, local, sent.bytes_sent));
    if root {
        let el = per_rank.iter().map(|r| r.0).fold(0.0, f64::max);
        let ps = (d.sim.gas().state.particle_steps - ps0) as f64;
        let cs = (d.sim.gas().state.collisions - c0) as f64;
        println!(
            "  {:>7} {:>8} {:>14} {:>14} {:>10}",
            "ranks", "steps", "particle-st/s", "collisions/s", "s/step"
        );
        println!(
            "  {ranks:>7} {steps:>8} {:>14.3e} {:>14.3e} {:>10.4}",
            ps / el,
            cs / el,
            el / steps as f64
        );
        for (r, (_, particles, bytes)) in per_rank.iter().enumerate() {
            println!(
                "          rank {r}: {particles} particles, {:.0} bytes sent per step",
                *bytes as f64 / steps as f64
            );
        }
        let shares = time_shares(&d.sim.state.clock.stages);
        println!("          rank 0's time share: {shares}");
    }
    Ok(())
}

/// One shell step as a coupled run takes it: pressure forces, stable step, element update.
fn shell_step(part: &mut ShellPart, f: &mut [[f64; 3]], p: f64) {
    f.iter_mut().for_each(|v| *v = [0.0; 3]);
    part.add_pressure(p, f);
    let dt = part.stable_dt();
    part.step(dt, f);
}

fn shell(elements: usize, warmup: u64, steps: u64, threads: &[usize]) -> Result<()> {
    let n = ((elements as f64).sqrt().round() as usize).max(1);
    let (side, h, p) = (0.5, 0.005, 20e6);
    let (mesh, _) = generate_plate([0.0; 3], 2, [side, side], None, [n, n], h);
    let (mat, _) = preset("Weldox-700E").ok_or_else(|| anyhow!("preset"))?;
    let mut part = ShellPart::new(mesh, mat, DEFAULT_INTEGRATION_POINTS, DEFAULT_HOURGLASS)
        .map_err(|e| anyhow!("{e}"))?;
    for a in part.nodes_where(|x| x[0].abs().max(x[1].abs()) > 0.5 * side - 1e-9) {
        part.fix(a, [true; 6]);
    }
    let ne = part.elements.len();
    println!(
        "bench shell: clamped {side} m Weldox-700E plate, {h} m, {n}x{n} = {ne} elements, \
         {DEFAULT_INTEGRATION_POINTS} points, {p:.1e} Pa; warm-up {warmup} steps"
    );
    let mut f = vec![[0.0; 3]; part.nodes()];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(*threads.iter().max().unwrap_or(&2))
        .build()?;
    let t = Instant::now();
    pool.install(|| {
        for _ in 0..warmup {
            shell_step(&mut part, &mut f, p);
        }
    });
    let yielded = part
        .element_plastic_strain()
        .iter()
        .filter(|e| **e > 0.0)
        .count();
    println!(
        "  warm-up: {:.1} s, t = {:.3e} s, {yielded} of {ne} elements yielded, centre deflection {:.2e} m",
        t.elapsed().as_secs_f64(),
        part.time,
        part.x.iter().map(|x| x[2]).fold(0.0, f64::max)
    );
    let e = part.energies();
    println!(
        "  energies: external work {:.3e} J, kinetic {:.3e}, internal {:.3e} (plastic {:.3e}), \
         hourglass {:.1}% of internal",
        e.external_work,
        e.kinetic,
        e.internal,
        e.plastic_work,
        100.0 * e.hourglass / e.internal
    );
    println!(
        "  {:>7} {:>8} {:>16} {:>10} {:>22}",
        "threads", "steps", "element-steps/s", "s/step", "yielded at the end"
    );
    for &nt in threads {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build()?;
        let mut s = part.clone();
        let t = Instant::now();
        pool.install(|| {
            for _ in 0..steps {
                shell_step(&mut s, &mut f, p);
            }
        });
        let el = t.elapsed().as_secs_f64();
        let yielded = s
            .element_plastic_strain()
            .iter()
            .filter(|e| **e > 0.0)
            .count();
        println!(
            "  {nt:>7} {steps:>8} {:>16.3e} {:>10.2e} {:>22}",
            (ne as u64 * steps) as f64 / el,
            el / steps as f64,
            format!("{yielded} of {ne}")
        );
    }
    Ok(())
}

/// The settling case's constants, as `benches/liggghts/settle.in` sets them.
const DEM_YOUNGS: f64 = 5.0e6;
const DEM_POISSON: f64 = 0.3;
const DEM_RESTITUTION: f64 = 0.5;
const DEM_FRICTION: f64 = 0.5;
const DEM_GRAVITY: f64 = 9.81;

/// Spheres of a LIGGGHTS data file, in id order: (centre, radius, density), and the box.
struct DemCase {
    spheres: Vec<([f64; 3], f64, f64)>,
    lo: [f64; 3],
    hi: [f64; 3],
    source: String,
}

/// Read a LIGGGHTS data file of `atom_style granular` (Atoms lines: id type diameter
/// density x y z).
fn read_liggghts_data(path: &std::path::Path) -> Result<DemCase> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    let mut count = None;
    let mut atoms: Vec<(u64, [f64; 3], f64, f64)> = vec![];
    let mut in_atoms = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| -> Result<f64> {
            w.get(k)
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| anyhow!("{}:{}: bad number in {line:?}", path.display(), n + 1))
        };
        if in_atoms && w.len() >= 7 && w[0].parse::<u64>().is_ok() {
            let id: u64 = w[0].parse()?;
            atoms.push((id, [num(4)?, num(5)?, num(6)?], 0.5 * num(2)?, num(3)?));
            continue;
        }
        match (w.len(), w.last().copied()) {
            (2, Some("atoms")) => count = Some(w[0].parse::<usize>()?),
            (4, Some(k @ ("xhi" | "yhi" | "zhi"))) => {
                let d = match k {
                    "xhi" => 0,
                    "yhi" => 1,
                    _ => 2,
                };
                lo[d] = num(0)?;
                hi[d] = num(1)?;
            }
            _ => in_atoms = w[0] == "Atoms",
        }
    }
    if count != Some(atoms.len()) {
        return Err(anyhow!(
            "{}: {} atoms read, header says {count:?}",
            path.display(),
            atoms.len()
        ));
    }
    atoms.sort_by_key(|a| a.0);
    Ok(DemCase {
        spheres: atoms.into_iter().map(|(_, x, r, d)| (x, r, d)).collect(),
        lo,
        hi,
        source: path.display().to_string(),
    })
}

/// The lattice of `benches/liggghts/gen.py`, same formula: `side^3` spheres of radius 1 mm,
/// spacing 2.2 mm, jittered by +-0.05 R in x and y by a fixed hash of the index.
fn dem_lattice(n: usize) -> DemCase {
    let side = (n as f64).cbrt().round() as usize;
    let r = 1e-3;
    let a = 2.2 * r;
    let l = side as f64 * a;
    let jit = |i: u64, k: u64| {
        let h = (i * 2_654_435_761 + k * 40_503) % (1u64 << 32);
        (h as f64 / 4_294_967_296.0 - 0.5) * 0.1 * r
    };
    let mut spheres = Vec::with_capacity(side.pow(3));
    let mut i = 0u64;
    for kz in 0..side {
        for ky in 0..side {
            for kx in 0..side {
                let x = (kx as f64 + 0.5) * a + jit(i, 0);
                let y = (ky as f64 + 0.5) * a + jit(i, 1);
                let z = (kz as f64 + 0.5) * a + r;
                spheres.push(([x, y, z], r, 2500.0));
                i += 1;
            }
        }
    }
    DemCase {
        spheres,
        lo: [0.0; 3],
        hi: [l, l, 3.0 * l],
        source: format!("gen.py lattice {side}^3"),
    }
}

fn dem_part(case: &DemCase) -> Result<brisance::dem::DemPart> {
    use brisance::dem::{ContactModel, DemPart, SphereMaterial, Wall};
    let density = case.spheres.first().map_or(2500.0, |s| s.2);
    if case.spheres.iter().any(|s| s.2 != density) {
        return Err(anyhow!("bench dem: the spheres must share one density"));
    }
    let keywords: toml::Table = format!(
        "normal = \"hertz\"\ndamping = \"restitution\"\nrestitution = {DEM_RESTITUTION}\n\
         tangential = \"history\"\nsheark = \"mindlin\"\nfrics = {DEM_FRICTION}\nfricd = {DEM_FRICTION}\n"
    )
    .parse()?;
    let contact = ContactModel::from_keywords(&keywords).map_err(|e| anyhow!("{e}"))?;
    let material = SphereMaterial {
        density,
        youngs_modulus: DEM_YOUNGS,
        poisson_ratio: DEM_POISSON,
    };
    let mut p =
        DemPart::new(material, contact, [0.0, 0.0, -DEM_GRAVITY]).map_err(|e| anyhow!("{e}"))?;
    for &(x, r, _) in &case.spheres {
        p.add_sphere(x, [0.0; 3], r);
    }
    // LIGGGHTS's wall/gran walls of atom type 1: the grain's own elastic constants
    let (lo, hi) = (case.lo, case.hi);
    let planes = [
        ("floor", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ("x0", [lo[0], 0.0, 0.0], [1.0, 0.0, 0.0]),
        ("x1", [hi[0], 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ("y0", [0.0, lo[1], 0.0], [0.0, 1.0, 0.0]),
        ("y1", [0.0, hi[1], 0.0], [0.0, -1.0, 0.0]),
    ];
    for (name, point, normal) in planes {
        let mut w = Wall::plane(name, point, normal, contact);
        w.youngs_modulus = DEM_YOUNGS;
        w.poisson_ratio = DEM_POISSON;
        p.add_wall(w).map_err(|e| anyhow!("{e}"))?;
    }
    Ok(p)
}

/// Mean height of the spheres, m, summed in id order.
fn mean_height(p: &brisance::dem::DemPart) -> f64 {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by_key(|&i| p.id[i]);
    order.iter().map(|&i| p.x[i][2]).sum::<f64>() / p.len() as f64
}

/// Bits of every sphere's position and velocity, in id order.
fn dem_fingerprint(p: &brisance::dem::DemPart) -> Vec<u64> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by_key(|&i| p.id[i]);
    order
        .iter()
        .flat_map(|&i| p.x[i].into_iter().chain(p.v[i]).map(f64::to_bits))
        .collect()
}

fn dem(
    data: Option<&std::path::Path>,
    spheres: usize,
    steps: u64,
    dt: f64,
    report: u64,
    threads: &[usize],
) -> Result<()> {
    let case = match data {
        Some(f) => read_liggghts_data(f)?,
        None => dem_lattice(spheres),
    };
    let base = dem_part(&case)?;
    let n = base.len();
    println!(
        "bench dem: {n} Hertz spheres from {} (box {:.4} x {:.4} m, floor z = 0), E = {DEM_YOUNGS:.1e} Pa, \
         nu = {DEM_POISSON}, density {}, restitution {DEM_RESTITUTION}, friction {DEM_FRICTION} \
         (tangential history, Mindlin), gravity {DEM_GRAVITY}; {steps} steps of {dt:.1e} s per thread count",
        case.source,
        case.hi[0] - case.lo[0],
        case.hi[1] - case.lo[1],
        base.material.density
    );
    println!(
        "  stable step estimate at the start: {:.3e} s",
        base.stable_dt()
    );
    let mut prints: Vec<Vec<u64>> = vec![];
    for &nt in threads {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build()?;
        let mut p = base.clone();
        let mut dt_min = f64::INFINITY;
        let mut log = vec![];
        let t = Instant::now();
        pool.install(|| {
            for s in 1..=steps {
                p.step(dt);
                if s % 100 == 0 {
                    dt_min = dt_min.min(p.stable_dt());
                }
                if report > 0 && s % report == 0 {
                    log.push(format!(
                        "{s}: {:.5e} at {:.1} s",
                        mean_height(&p),
                        t.elapsed().as_secs_f64()
                    ));
                }
            }
        });
        let el = t.elapsed().as_secs_f64();
        let (pairs, walls) = p.contact_count();
        let z = mean_height(&p);
        let e = p.energies();
        println!(
            "  threads {nt}: {steps} steps in {el:.2} s, {:.4e} sphere-steps/s; mean z {z:.6e} m \
             (by step {}); {pairs} touching pairs, {walls} wall contacts; kinetic {:.3e} J; \
             {} neighbour-list builds; smallest stable step estimate {dt_min:.3e} s{}",
            p.sphere_steps as f64 / el,
            log.join(", "),
            e.translational + e.rotational,
            p.neighbour_builds(),
            if dt_min < dt {
                " (BELOW the step used)"
            } else {
                ""
            }
        );
        let print = dem_fingerprint(&p);
        // FNV-1a over the bits: compares runs of different builds
        let hash = print.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b).wrapping_mul(0x0100_0000_01b3)
        });
        println!(
            "RESULT spheres={n} threads={nt} steps={steps} seconds={el:.4} sphere_steps_per_s={:.6e} \
             zmean={z:.9e} dt_min={dt_min:.4e} state={hash:016x}",
            p.sphere_steps as f64 / el
        );
        prints.push(print);
    }
    if prints.len() > 1 {
        let same = prints.iter().all(|f| *f == prints[0]);
        println!(
            "  final positions and velocities bitwise identical across thread counts: {}",
            if same { "yes" } else { "NO" }
        );
    }
    Ok(())
}
