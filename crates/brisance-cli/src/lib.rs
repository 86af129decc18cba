//! `brisance`: run, resume, validate and benchmark blast cases. The command line lives in
//! this library so that the Python package can install the same `brisance` command.

use anyhow::{anyhow, Context, Result};
use brisance::driver::Progress;
use brisance::output::{self, Writer};
use brisance::{Driver, Overrides};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

mod bench;

#[derive(Parser)]
#[command(
    name = "brisance",
    version,
    about = "Particle blast simulation: CPM and PBM gas particles"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file into a results folder.
    Run {
        case: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar and no start-up listing.
        #[arg(long)]
        quiet: bool,
        /// Override a case value by its dotted path, e.g. --set gas.model=cpm (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Multiply every gas particle count by this factor.
        #[arg(long)]
        resolution: Option<f64>,
        /// Write checkpoint.bin into the results folder every T seconds of simulated time.
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
        /// Write into a results folder that is not empty.
        #[arg(long)]
        force: bool,
        /// Stop once simulated time reaches T, leaving a checkpoint for `brisance resume`.
        #[arg(long, value_name = "T")]
        stop_at: Option<f64>,
    },
    /// Continue a run from the checkpoint in its results folder.
    Resume {
        dir: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        quiet: bool,
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Check a case file and print it with every default filled in.
    Validate {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        resolution: Option<f64>,
    },
    /// Fill a case's soil box with spheres (gravity deposition, cut at the surface,
    /// settling) and write the packing its runs load (`dem.packing`).
    Pack {
        case: PathBuf,
        /// The packing file to write (default: the case's `dem.packing`).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Version, presets with their sources, and the machine's thread count.
    Info,
    /// Benchmarks (`brisance bench gas`).
    Bench {
        #[command(subcommand)]
        which: bench::Which,
    },
}

fn threads(n: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = n {
        b = b.num_threads(n);
    }
    Ok(b.build()?)
}

fn progress_bar(quiet: bool, end: f64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(1_000_000);
    pb.set_style(
        ProgressStyle::with_template(
            "{bar:30.cyan/blue} {percent:>3}% {msg} [{elapsed_precise}, ETA {eta}]",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    pb.set_message(format!("t = 0 / {end:.3e} s"));
    pb
}

fn drive(sim: &mut Driver, quiet: bool) -> Result<()> {
    // Ctrl-C or SIGTERM (a cluster's time limit): finish the step, flush, checkpoint
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // (a second run in the same process keeps the handler of the first)
    if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed)) {
        if !matches!(e, ctrlc::Error::MultipleHandlers) {
            return Err(anyhow!("cannot install the signal handler: {e}"));
        }
    }
    sim.interrupt = Some(flag);
    let pb = progress_bar(quiet, sim.end_time());
    let mut last = Instant::now();
    let mut cb = |p: &Progress| {
        if last.elapsed().as_millis() >= 100 || p.t >= p.end_time {
            last = Instant::now();
            pb.set_position((p.t / p.end_time * 1e6) as u64);
            pb.set_message(format!(
                "t = {:.4e} s, step {}, {} particles",
                p.t, p.step, p.particles
            ));
        }
    };
    let r = sim.run(&mut cb);
    pb.finish_and_clear();
    r.map_err(|e| anyhow!("{e}"))?;
    if sim.interrupted {
        let dir = sim.writer.as_ref().map(|w| w.dir.display().to_string());
        eprintln!(
            "# interrupted at t = {:.6e} s (step {}): histories flushed and a checkpoint written; continue with `brisance resume {}`",
            sim.sim.t,
            sim.sim.step,
            dir.unwrap_or_default()
        );
        std::process::exit(130);
    }
    if !sim.finished() {
        println!(
            "# stopped at t = {:.6e} s with a checkpoint; continue with `brisance resume`",
            sim.sim.t
        );
        return Ok(());
    }
    if !quiet {
        print_end(sim);
    }
    Ok(())
}

fn print_end(d: &Driver) {
    let h = &d.hist;
    if let Some(f) = h.last_front {
        println!(
            "front at t = {:.4e} s: radius {:.3} m, peak air density {:.3} kg/m^3 at {:.3} m, 99% explosive mass within {:.3} m",
            d.sim.t, f.radius, f.peak_air_density, f.peak_air_density_radius, f.he_99_radius
        );
    }
    println!(
        "energy ledger: largest relative residual {:.2e}",
        h.max_ledger_residual
    );
    print!("{}", output::timing_report(&d.sim));
}

/// Run the command line on `args` (the first is the program name).
pub fn main_from<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    match cli.command {
        Command::Run {
            case,
            out,
            threads: nt,
            quiet,
            set,
            resolution,
            checkpoint_every,
            force,
            stop_at,
        } => {
            let ov = Overrides { set, resolution };
            let c = match brisance::load_file(&case, &ov) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::exit(2);
                }
            };
            let pool = threads(nt)?;
            pool.install(|| -> Result<()> {
                let mut sim = match Driver::new(&c) {
                    Ok(d) => d,
                    Err(e) => {
                        eprintln!("error: {}: {e}", case.display());
                        std::process::exit(2);
                    }
                };
                for w in &sim.sim.model.derived.warnings {
                    eprintln!("warning: {w}");
                }
                if !quiet {
                    print!(
                        "{}",
                        output::resolved_toml(&sim.sim.model).map_err(|e| anyhow!(e))?
                    );
                    println!("# running on {} threads", rayon::current_num_threads());
                }
                sim.writer =
                    Some(Writer::create(&out, &sim.sim, &sim.hist, force).map_err(|e| anyhow!(e))?);
                sim.checkpoint_every = checkpoint_every;
                sim.stop_at = stop_at;
                drive(&mut sim, quiet)
            })
        }
        Command::Resume {
            dir,
            threads: nt,
            quiet,
            checkpoint_every,
        } => {
            let (case, state, hist) = output::read_checkpoint(&dir).map_err(|e| anyhow!(e))?;
            let pool = threads(nt)?;
            pool.install(|| -> Result<()> {
                let mut sim =
                    Driver::from_checkpoint(&case, state, hist).map_err(|e| anyhow!("{e}"))?;
                sim.writer =
                    Some(Writer::reopen(&dir, &sim.sim, &sim.hist).map_err(|e| anyhow!(e))?);
                sim.checkpoint_every = checkpoint_every;
                if !quiet {
                    println!(
                        "# resuming {} at t = {:.6e} s, step {}",
                        dir.display(),
                        sim.sim.t,
                        sim.sim.step
                    );
                }
                drive(&mut sim, quiet)
            })
        }
        Command::Validate {
            case,
            set,
            resolution,
        } => {
            let c = match brisance::load_file(&case, &Overrides { set, resolution }) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::exit(2);
                }
            };
            let sim = brisance::Sim::new(&c).map_err(|e| anyhow!("{e}"))?;
            print!(
                "{}",
                output::resolved_toml(&sim.model).map_err(|e| anyhow!(e))?
            );
            println!("# {}: valid", case.display());
            Ok(())
        }
        Command::Pack {
            case,
            out,
            threads: n,
            set,
        } => {
            let text = std::fs::read_to_string(&case)
                .with_context(|| format!("cannot read {}", case.display()))?;
            let ov = Overrides {
                set,
                resolution: None,
            };
            let c = match brisance::load_str(&text, &case.display().to_string(), &ov) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::exit(2);
                }
            };
            let Some(d) = c.dem.as_ref() else {
                eprintln!(
                    "error: {}: the case has no [dem] table to pack",
                    case.display()
                );
                std::process::exit(2);
            };
            let base = case.parent().unwrap_or(std::path::Path::new(""));
            let out = match (out, &d.packing) {
                (Some(o), _) => o,
                (None, Some(p)) => base.join(p),
                (None, None) => {
                    eprintln!(
                        "error: {}: give --out FILE or dem.packing for the packing to write",
                        case.display()
                    );
                    std::process::exit(2);
                }
            };
            let pool = threads(n)?;
            let clock = std::time::Instant::now();
            let mut last = std::time::Instant::now();
            let (body, report) = pool
                .install(|| {
                    brisance::sim::packing::pack(&c, &mut |phase, t, ke| {
                        if last.elapsed().as_secs_f64() > 5.0 {
                            eprintln!("  {phase}: t = {t:.3} s, kinetic energy {ke:.3e} J");
                            last = std::time::Instant::now();
                        }
                    })
                })
                .map_err(|e| anyhow!("{e}"))?;
            brisance::sim::dem::write_packing(&out, &body.part).map_err(|e| anyhow!(e))?;
            println!(
                "packed {} spheres into {}: packing fraction {:.4} of the soil volume, sphere density {:.1} kg/m^3 for the bulk density; deposition {:.3} s and settling {:.3} s simulated in {} steps, {:.1} s wall on {} threads",
                report.spheres,
                out.display(),
                report.packing_fraction,
                report.sphere_density,
                report.deposition_time,
                report.settling_time,
                report.steps,
                clock.elapsed().as_secs_f64(),
                pool.current_num_threads()
            );
            Ok(())
        }
        Command::Info => {
            println!("brisance {}", env!("CARGO_PKG_VERSION"));
            println!("threads available: {}", rayon::current_num_threads());
            println!("\nexplosive presets (charges.explosive):");
            for p in brisance::case::presets::EXPLOSIVES {
                println!(
                    "  {:<4} density {} kg/m^3, energy_density {:.3e} J/m^3, gamma {}, detonation_velocity {} m/s, co_volume {}",
                    p.name, p.density, p.energy_density, p.gamma, p.detonation_velocity, p.co_volume
                );
                println!("       source: {}", p.source);
            }
            let a = &brisance::case::presets::AIR;
            println!("\nair preset (air.preset = \"air\"):");
            println!(
                "  density {} kg/m^3, energy_density {:.3e} J/m^3, gamma {}",
                a.density, a.energy_density, a.gamma
            );
            println!("  source: {}", a.source);
            Ok(())
        }
        Command::Bench { which } => bench::run(which).context("benchmark"),
    }
}
