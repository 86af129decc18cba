//! `brisance bench gas`: particle-steps and collisions per second of the free-air case at a
//! chosen size, for several thread counts in one run (side by side on the same machine).

use anyhow::{anyhow, Result};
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
}

pub fn run(w: Which) -> Result<()> {
    let Which::Gas {
        particles,
        warmup,
        steps,
        threads,
    } = w;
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
