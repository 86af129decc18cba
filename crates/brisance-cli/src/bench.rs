//! `brisance bench gas`: particle-steps and collisions per second of the free-air case at a
//! chosen size, for several thread counts in one run (side by side on the same machine).
//! `brisance bench shell`: element updates per second of a clamped steel plate under a
//! uniform pressure, likewise.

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
}

pub fn run(w: Which) -> Result<()> {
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
        while sim.sim.t < warmup {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(())
    })?;
    println!(
        "  warm-up: {} steps in {:.1} s, {} particles active",
        sim.sim.step,
        t.elapsed().as_secs_f64(),
        sim.sim.gas.state.particles.len()
    );
    println!(
        "  {:>7} {:>8} {:>14} {:>14} {:>10}",
        "threads", "steps", "particle-st/s", "collisions/s", "s/step"
    );
    let saved = sim.sim.state();
    let hist = sim.hist.clone();
    for &nt in &threads {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build()?;
        let mut s = pool
            .install(|| Driver::from_checkpoint(&case, saved.clone(), hist.clone()))
            .map_err(|e| anyhow!("{e}"))?;
        s.sim.timing = Default::default();
        let (ps0, c0) = (s.sim.gas.state.particle_steps, s.sim.gas.state.collisions);
        let t = Instant::now();
        pool.install(|| -> Result<()> {
            for _ in 0..steps {
                s.step().map_err(|e| anyhow!("{e}"))?;
            }
            Ok(())
        })?;
        let el = t.elapsed().as_secs_f64();
        let ps = (s.sim.gas.state.particle_steps - ps0) as f64;
        let cs = (s.sim.gas.state.collisions - c0) as f64;
        println!(
            "  {nt:>7} {steps:>8} {:>14.3e} {:>14.3e} {:>10.4}",
            ps / el,
            cs / el,
            el / steps as f64
        );
        let tm = &s.sim.timing;
        let tot = tm.total();
        let parts: Vec<String> = tm
            .phases()
            .iter()
            .map(|(n, x)| format!("{n} {:.0}%", 100.0 * x / tot))
            .collect();
        println!("          time share: {}", parts.join(", "));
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
