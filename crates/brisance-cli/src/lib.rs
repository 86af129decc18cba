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

mod setup_error;
use setup_error::refuse_setup;

mod bench;

#[derive(Parser)]
#[command(
    name = "brisance",
    version = brisance::VERSION,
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
    /// Pour a pile of a soil preset's spheres onto a rough floor and measure its angle of
    /// repose (docs/dem-model.md, "Angle of repose").
    Repose {
        /// Soil preset: sand_dry or sand_wet.
        #[arg(long, default_value = "sand_dry")]
        preset: String,
        /// Spheres poured (the fixed spheres of the floor are extra).
        #[arg(long, default_value_t = 3000)]
        spheres: usize,
        /// Mean sphere radius, m (radii uniform within +-10%).
        #[arg(long, default_value_t = 5.5e-3)]
        radius: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        threads: Option<usize>,
        /// Sphere-sphere friction FRICS = FRICD instead of the preset's (0 means 3 DOF).
        #[arg(long)]
        friction: Option<f64>,
        /// Rolling friction FRICR instead of the preset's.
        #[arg(long)]
        rolling_friction: Option<f64>,
        /// NORMK instead of the preset's.
        #[arg(long)]
        normk: Option<f64>,
        /// Write the settled pile as CSV (x_m,y_m,z_m,radius_m,fixed).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Pour nothing: fit the angle of a pile written by --out (bins of 2 --radius).
        #[arg(long, value_name = "CSV")]
        measure: Option<PathBuf>,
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

/// `brisance repose --measure`: the angle of a pile written by `--out`, with the fit's
/// default sectors and band; the poured spheres beyond the floor's outermost fixed sphere
/// are left out, as in the run itself.
fn measure_pile(path: &std::path::Path, radius: f64) -> Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let (mut poured, mut floor) = (vec![], 0.0f64);
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow!("{}:{}: {e}", path.display(), n + 1))?;
        if f.len() != 5 {
            return Err(anyhow!(
                "{}:{}: expected x,y,z,radius,fixed",
                path.display(),
                n + 1
            ));
        }
        if f[4] != 0.0 {
            // (the floor's edge as the run drew it: its outermost lattice centre)
            floor = floor.max(f[0].hypot(f[1]));
        } else {
            poured.push(([f[0], f[1], f[2]], f[3]));
        }
    }
    poured.retain(|(x, _)| x[0].hypot(x[1]) <= floor);
    let x: Vec<[f64; 3]> = poured.iter().map(|p| p.0).collect();
    let r: Vec<f64> = poured.iter().map(|p| p.1).collect();
    let o = brisance::repose::ReposeOptions::default();
    let fit = brisance::repose::fit_angle(&x, &r, 2.0 * radius, o.sectors, o.band)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let angles: Vec<String> = fit
        .sectors
        .iter()
        .map(|f| format!("{:.1}", f.angle_deg))
        .collect();
    println!(
        "angle of repose {:.1} deg, sd {:.1} deg over {} sectors ({}), {} spheres on the floor of {}",
        fit.angle_deg,
        fit.sector_sd_deg,
        fit.sectors.len(),
        angles.join(", "),
        x.len(),
        path.display()
    );
    Ok(())
}

/// The packing file a case names (`dem.packing`, relative to the case file) when it does not
/// exist yet: `brisance validate` checks the rest of the case before it is made.
fn packing_to_make(case: &std::path::Path, ov: &Overrides) -> Option<PathBuf> {
    let text = std::fs::read_to_string(case).ok()?;
    let c = brisance::load_str(&text, &case.display().to_string(), ov).ok()?;
    let file = c.dem?.packing?;
    let p = case.parent().unwrap_or(std::path::Path::new("")).join(file);
    (!p.exists()).then_some(p)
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
                    Err(e) => refuse_setup(&case, &e, &ov.set),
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
            let ov = Overrides { set, resolution };
            // a packing still to be made: the case is loaded with the case file standing in
            // for it (so that loading does not refuse it), then set up with an empty soil
            let to_make = packing_to_make(&case, &ov);
            let mut load = ov.clone();
            if to_make.is_some() {
                let me = std::path::absolute(&case).unwrap_or(case.clone());
                load.set
                    .push(format!("dem.packing={:?}", me.display().to_string()));
            }
            let mut c = match brisance::load_file(&case, &load) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::exit(2);
                }
            };
            if let (Some(p), Some(d)) = (&to_make, c.dem.as_mut()) {
                d.packing = Some(p.display().to_string());
            }
            let sim = match brisance::sim::dem::with_packing_to_make(|| brisance::Sim::new(&c)) {
                Ok(s) => s,
                Err(e) => refuse_setup(&case, &e, &ov.set),
            };
            print!(
                "{}",
                output::resolved_toml(&sim.model).map_err(|e| anyhow!(e))?
            );
            if let Some(p) = &to_make {
                println!(
                    "# dem.packing: {} is still to be made: `brisance pack {}` writes it",
                    p.display(),
                    case.display()
                );
            }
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
            let header = brisance::dem::packing_file::PackingHeader::new(&c, &body.part)
                .map_err(|e| anyhow!(e))?;
            brisance::sim::dem::write_packing(&out, &body.part, &header).map_err(|e| anyhow!(e))?;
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
            if !report.at_rest {
                eprintln!(
                    "warning: the packing reached its time bound before coming to rest (kinetic energy above 1e-4 of M g R per sphere); check its packing fraction and profile below before using it"
                );
            }
            println!("packing fraction by depth (slab: lower and upper face, m; fraction; against the whole box):");
            for (z1, z2, phi) in &report.profile {
                println!(
                    "  {z1:+.4} .. {z2:+.4}  {phi:.4}  {:+.2}%",
                    100.0 * (phi / report.packing_fraction - 1.0)
                );
            }
            Ok(())
        }
        Command::Repose {
            preset,
            spheres,
            radius,
            seed,
            threads: n,
            friction,
            rolling_friction,
            normk,
            out,
            measure,
        } => {
            if let Some(path) = measure {
                return measure_pile(&path, radius);
            }
            let opts = brisance::repose::ReposeOptions {
                preset,
                spheres,
                radius,
                seed,
                friction,
                rolling: rolling_friction,
                normk,
                ..Default::default()
            };
            if let Err(e) = opts.validate() {
                eprintln!("error: repose: {e}");
                std::process::exit(2);
            }
            let pool = threads(n)?;
            let clock = Instant::now();
            let mut last = Instant::now();
            let (part, r) = pool
                .install(|| {
                    brisance::repose::pour(&opts, &mut |t, released, ke| {
                        if last.elapsed().as_secs_f64() > 10.0 {
                            eprintln!(
                                "  t = {t:.3} s, {released} spheres released, kinetic energy {ke:.3e} J"
                            );
                            last = Instant::now();
                        }
                    })
                })
                .map_err(|e| anyhow!("repose: {e}"))?;
            let wall = clock.elapsed().as_secs_f64();
            if let Some(path) = &out {
                let floor = r.floor_spheres as u64;
                let mut text = String::from("x_m,y_m,z_m,radius_m,fixed\n");
                let mut order: Vec<usize> = (0..part.len()).collect();
                order.sort_unstable_by_key(|&i| part.id[i]);
                for i in order {
                    let p = part.x[i];
                    text += &format!(
                        "{:.9e},{:.9e},{:.9e},{:.9e},{}\n",
                        p[0],
                        p[1],
                        p[2],
                        part.radius[i],
                        u8::from(part.id[i] < floor)
                    );
                }
                std::fs::write(path, text)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            let angles: Vec<String> = r
                .fit
                .sectors
                .iter()
                .map(|f| format!("{:.1}", f.angle_deg))
                .collect();
            println!(
                "angle of repose {:.1} deg, sd {:.1} deg over {} sectors ({}), fitted over {:.0}-{:.0}% of the pile radius",
                r.fit.angle_deg,
                r.fit.sector_sd_deg,
                r.fit.sectors.len(),
                angles.join(", "),
                100.0 * opts.band.0,
                100.0 * opts.band.1
            );
            println!(
                "pile of {} spheres (mean radius {:.2} mm, {} preset{}) on a floor of {} fixed spheres: radius {:.3} m, height {:.3} m; {} ended off the floor",
                r.spheres,
                opts.radius * 1e3,
                opts.preset,
                match (opts.friction, opts.rolling, opts.normk) {
                    (None, None, None) => String::new(),
                    (f, c, k) => format!(
                        " with{}{}{}",
                        f.map(|f| format!(" friction {f}")).unwrap_or_default(),
                        c.map(|c| format!(" rolling friction {c}")).unwrap_or_default(),
                        k.map(|k| format!(" normk {k}")).unwrap_or_default()
                    ),
                },
                r.floor_spheres,
                r.pile_radius,
                r.height,
                r.off_floor
            );
            println!(
                "poured in {:.3} s, settled {:.3} s more ({}: kinetic energy {:.2e} of its peak {:.3e} J); {} steps of {:.3e} s, {:.3e} sphere-steps, {:.1} s wall on {} threads",
                r.pour_time,
                r.settling_time,
                if r.settled { "at rest" } else { "time bound reached" },
                r.final_kinetic / r.peak_kinetic.max(f64::MIN_POSITIVE),
                r.peak_kinetic,
                r.steps,
                r.step,
                r.sphere_steps as f64,
                wall,
                pool.current_num_threads()
            );
            if r.pile_radius > r.floor_radius - 2.0 * opts.radius {
                eprintln!("warning: the pile reached the edge of the rough floor; the angle is that of a truncated pile");
            }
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
