//! `brisance`: run, resume, validate and benchmark blast cases. The command line lives in
//! this library so that the Python package can install the same `brisance` command.

use anyhow::{anyhow, Context, Result};
use brisance::driver::{Ending, Progress};
use brisance::output;
use brisance::{Driver, Overrides};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

mod setup_error;
use setup_error::refuse_setup;

mod bench;
mod info;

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
    Run(RunArgs),
    /// Continue a run from the checkpoint in its results folder.
    Resume {
        dir: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        quiet: bool,
        #[arg(long, value_name = "T", value_parser = positive_time, allow_hyphen_values = true)]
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
        /// Pack nothing: measure this packing file in the case's soil box (packing
        /// fraction, its profile, coordination number, radii).
        #[arg(long, conflicts_with = "out")]
        measure: Option<PathBuf>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Pour a pile of a soil preset's spheres onto a rough floor and measure its angle of
    /// repose (docs/dem-model.md, "Angle of repose").
    Repose(ReposeArgs),
    /// Version, presets with their sources, and the machine's thread count.
    Info,
    /// Benchmarks (`brisance bench gas`).
    Bench {
        #[command(subcommand)]
        which: bench::Which,
    },
}

#[derive(clap::Args)]
struct RunArgs {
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
    /// Write checkpoint.bin into the results folder every T of simulated time (seconds,
    /// or with a unit: `0.5 ms`).
    #[arg(long, value_name = "T", value_parser = positive_time, allow_hyphen_values = true)]
    checkpoint_every: Option<f64>,
    /// Write into a results folder that is not empty.
    #[arg(long)]
    force: bool,
    /// Stop once simulated time reaches T (seconds, or with a unit), leaving a
    /// checkpoint for `brisance resume`.
    #[arg(long, value_name = "T", value_parser = positive_time, allow_hyphen_values = true)]
    stop_at: Option<f64>,
}

#[derive(clap::Args)]
struct ReposeArgs {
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
}

/// Bad input (a case, an option, a file): reported as `error: ...` with exit status 2,
/// where a run that fails exits with 1.
#[derive(Debug)]
pub struct BadInput(pub String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for BadInput {}

fn bad(m: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(m.into()))
}

/// Run the command line on `args` and return its exit status: 0, 1 for a run that
/// failed, 2 for bad input, 128 + the signal's number for a run stopped by SIGINT (130)
/// or SIGTERM (143). Errors are printed as `error: ...`.
pub fn main_status<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    match main_from(args) {
        Ok(status) => status,
        Err(e) => {
            if process_rank() == 0 {
                eprintln!("error: {e:#}");
            }
            if e.downcast_ref::<BadInput>().is_some() {
                2
            } else {
                1
            }
        }
    }
}

/// This process's rank in an `mpirun` job, from the launcher's environment (0 outside
/// one): every rank meets the same bad input, and only rank 0 says so.
pub(crate) fn process_rank() -> usize {
    ["OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
        .unwrap_or(0)
}

/// The ranks this process runs with: MPI's world when built with the `mpi` feature (one
/// rank outside `mpirun`), otherwise one.
fn ranks() -> Box<dyn brisance::parallel::Comm> {
    #[cfg(feature = "mpi")]
    if let Some(c) = brisance::parallel::mpi::MpiComm::init() {
        return Box::new(c);
    }
    Box::new(brisance::parallel::Serial::default())
}

/// A time option: seconds, or a number with a time unit as in a case file (`0.5 ms`);
/// it must be finite and above 0.
fn positive_time(s: &str) -> std::result::Result<f64, String> {
    let t = brisance::units::parse(s, brisance::units::Kind::Time)?;
    if t.is_finite() && t > 0.0 {
        Ok(t)
    } else {
        Err(format!(
            "`{s}` is not allowed: a time > 0 (s, ms, us or ns)"
        ))
    }
}

fn threads(n: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = n {
        if n == 0 {
            return Err(bad("--threads 0 is not allowed: at least 1"));
        }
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

/// SIGINT (Ctrl-C) and SIGTERM (a cluster's time limit) stop the run after its step, with
/// the histories flushed and a checkpoint; `signal` keeps which one arrived.
fn on_signals(stop: &Arc<AtomicBool>, signal: &Arc<AtomicUsize>) -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    for s in [SIGINT, SIGTERM] {
        signal_hook::flag::register_usize(s, signal.clone(), s as usize)
            .and_then(|_| signal_hook::flag::register(s, stop.clone()))
            .map_err(|e| anyhow!("cannot install the signal handler: {e}"))?;
    }
    Ok(())
}

/// Run the driver to its end, a stop or a signal; returns the exit status.
fn drive(sim: &mut Driver, quiet: bool) -> Result<i32> {
    let signal = Arc::new(AtomicUsize::new(0));
    on_signals(&sim.stop_flag(), &signal)?;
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
    let dir = sim
        .writer
        .as_ref()
        .map(|w| w.dir.display().to_string())
        .unwrap_or_default();
    let root = sim.sim.rank() == 0;
    match r.map_err(|e| anyhow!("{e}"))? {
        Ending::Interrupted if !root => Ok(128 + signal.load(Ordering::Relaxed).max(1) as i32),
        Ending::Interrupted => {
            eprintln!(
                "# interrupted at t = {:.6e} s (step {}): histories flushed and a checkpoint written; continue with `brisance resume {dir}`",
                sim.sim.t(),
                sim.sim.step(),
            );
            Ok(128 + signal.load(Ordering::Relaxed).max(1) as i32)
        }
        Ending::Stopped if !root => Ok(0),
        Ending::Stopped => {
            println!(
                "# stopped at t = {:.6e} s with a checkpoint; continue with `brisance resume {dir}`",
                sim.sim.t()
            );
            Ok(0)
        }
        Ending::Complete => {
            if !quiet {
                print_end(sim);
            }
            Ok(0)
        }
    }
}

fn print_end(d: &Driver) {
    let h = &d.hist;
    if let Some(f) = h.last_front {
        println!(
            "front at t = {:.4e} s: radius {:.3} m, peak air density {:.3} kg/m^3 at {:.3} m, 99% explosive mass within {:.3} m",
            d.sim.t(), f.radius, f.peak_air_density, f.peak_air_density_radius, f.he_99_radius
        );
    }
    println!(
        "energy ledger: largest relative residual {:.2e}",
        h.max_ledger_residual
    );
    print!("{}", output::timing_report(&d.sim));
}

/// A case file with `--set` and `--resolution` applied and validated.
fn load_case(case: &std::path::Path, ov: &Overrides) -> Result<brisance::Case> {
    brisance::load_file(case, ov).map_err(|e| bad(e.to_string()))
}

/// `brisance run`.
fn run_case(a: RunArgs) -> Result<i32> {
    let RunArgs {
        case,
        out,
        threads: nt,
        quiet,
        set,
        resolution,
        checkpoint_every,
        force,
        stop_at,
    } = a;
    let ov = Overrides { set, resolution };
    let c = load_case(&case, &ov)?;
    let pool = threads(nt)?;
    pool.install(|| -> Result<i32> {
        let mut sim = match Driver::open_on(&c, &out, force, ranks()) {
            Ok(d) => d,
            Err(brisance::RunError::Io(m)) => return Err(bad(m)),
            Err(e) => refuse_setup(&case, &e, &ov.set),
        };
        // every rank runs; rank 0 speaks
        let quiet = quiet || sim.sim.rank() != 0;
        if sim.sim.rank() == 0 {
            for w in &sim.sim.model.derived.warnings {
                eprintln!("warning: {w}");
            }
        }
        if !quiet {
            print!(
                "{}",
                output::resolved_toml(&sim.sim.model).map_err(|e| anyhow!(e))?
            );
            println!("{}", running_on(&sim));
        }
        sim.checkpoint_every = checkpoint_every;
        sim.stop_at = stop_at;
        drive(&mut sim, quiet)
    })
}

/// Where the run runs: its threads, and its ranks when there are several.
fn running_on(d: &Driver) -> String {
    let threads = rayon::current_num_threads();
    let ranks = d.sim.comm().size();
    if ranks > 1 {
        format!("# running on {ranks} ranks of {threads} threads each")
    } else {
        format!("# running on {threads} threads")
    }
}

/// `brisance resume`.
fn resume_run(
    dir: PathBuf,
    nt: Option<usize>,
    quiet: bool,
    checkpoint_every: Option<f64>,
) -> Result<i32> {
    let pool = threads(nt)?;
    pool.install(|| -> Result<i32> {
        let mut sim = Driver::resume_on(&dir, ranks()).map_err(|e| bad(e.to_string()))?;
        sim.checkpoint_every = checkpoint_every;
        let quiet = quiet || sim.sim.rank() != 0;
        if !quiet {
            println!(
                "# resuming {} at t = {:.6e} s, step {}",
                dir.display(),
                sim.sim.t(),
                sim.sim.step()
            );
        }
        drive(&mut sim, quiet)
    })
}

/// `brisance validate`: the case checked and printed with every default filled in, and
/// its model built (which reads its meshes and checks its packing, or says the packing is
/// still to be made).
fn validate_case(case: PathBuf, set: Vec<String>, resolution: Option<f64>) -> Result<i32> {
    let ov = Overrides { set, resolution };
    let c = load_case(&case, &ov)?;
    let checked = match brisance::driver::check(&c) {
        Ok(s) => s,
        Err(e) => refuse_setup(&case, &e, &ov.set),
    };
    print!(
        "{}",
        output::resolved_toml(&checked.model).map_err(|e| anyhow!(e))?
    );
    if let Some(p) = &checked.awaiting_packing {
        println!(
            "# dem.packing: {p} is still to be made: `brisance pack {}` writes it",
            case.display()
        );
    }
    println!("# {}: valid", case.display());
    Ok(0)
}

/// The case of `brisance pack`, with its `--set` overrides.
fn pack_case_file(case: &std::path::Path, set: Vec<String>) -> Result<brisance::Case> {
    let text = std::fs::read_to_string(case)
        .map_err(|e| bad(format!("cannot read {}: {e}", case.display())))?;
    let ov = Overrides {
        set,
        resolution: None,
    };
    let c = brisance::load_str(&text, &case.display().to_string(), &ov)
        .map_err(|e| bad(e.to_string()))?;
    if c.dem.is_none() {
        return Err(bad(format!(
            "{}: the case has no [dem] table to pack",
            case.display()
        )));
    }
    Ok(c)
}

/// `brisance pack`.
fn pack_case(
    case: PathBuf,
    out: Option<PathBuf>,
    n: Option<usize>,
    set: Vec<String>,
) -> Result<i32> {
    let c = pack_case_file(&case, set)?;
    let d = c.dem.as_ref().expect("checked");
    let base = case.parent().unwrap_or(std::path::Path::new(""));
    let out = match (out, &d.packing) {
        (Some(o), _) => o,
        (None, Some(p)) => base.join(p),
        (None, None) => {
            return Err(bad(format!(
                "{}: give --out FILE or dem.packing for the packing to write",
                case.display()
            )))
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
    let header =
        brisance::part::packing_file::PackingHeader::new(&c, &body.part).map_err(|e| anyhow!(e))?;
    brisance::part::packing_file::write_packing(&out, &body.part, &header)
        .map_err(|e| anyhow!(e))?;
    println!(
        "packed {} spheres into {}: sphere density {:.1} kg/m^3 for the bulk density; start pushed apart in {} passes ({:.1} s); deposition {:.3} s and settling {:.3} s simulated in {} steps, {:.1} s wall on {} threads",
        report.statistics.spheres,
        out.display(),
        report.sphere_density,
        report.start.0,
        report.start.1,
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
    print_statistics(&report.statistics);
    Ok(0)
}

/// `brisance pack CASE --measure FILE`.
fn measure_packing(
    case: PathBuf,
    file: PathBuf,
    n: Option<usize>,
    set: Vec<String>,
) -> Result<i32> {
    let c = pack_case_file(&case, set)?;
    let d = c.dem.as_ref().expect("checked");
    let packing = brisance::part::packing_file::read_packing(&file).map_err(bad)?;
    let (x, radius): (Vec<_>, Vec<_>) = packing.spheres.iter().copied().unzip();
    let stats = threads(n)?.install(|| brisance::sim::packing::statistics(&c, d, &x, &radius));
    println!("{}: {} spheres", file.display(), stats.spheres);
    print_statistics(&stats);
    Ok(0)
}

fn print_statistics(s: &brisance::sim::packing::PackingStatistics) {
    let [mean, sd, least, largest] = s.radius.map(|r| 1e3 * r);
    println!(
        "packing fraction {:.4} of the soil volume; coordination number {:.3} (inside, two diameters from the box's faces: {:.3}); radii {mean:.4} mm mean, {sd:.4} mm standard deviation, {least:.4} to {largest:.4} mm",
        s.packing_fraction, s.coordination, s.coordination_inner
    );
    println!("packing fraction by depth (slab: lower and upper face, m; fraction; against the whole box):");
    for (z1, z2, phi) in &s.profile {
        println!(
            "  {z1:+.4} .. {z2:+.4}  {phi:.4}  {:+.2}%",
            100.0 * (phi / s.packing_fraction - 1.0)
        );
    }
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

/// `brisance repose`: pour a pile and fit its angle (or fit a pile written before).
fn repose_pile(a: ReposeArgs) -> Result<i32> {
    let ReposeArgs {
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
    } = a;
    if let Some(path) = measure {
        return measure_pile(&path, radius).map(|_| 0);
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
        return Err(bad(format!("repose: {e}")));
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
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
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
    Ok(0)
}

/// Run the command line on `args` (the first is the program name); returns the exit
/// status of a run (see [`main_status`]).
pub fn main_from<I, T>(args: I) -> Result<i32>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    match cli.command {
        Command::Run(a) => run_case(a),
        Command::Resume {
            dir,
            threads,
            quiet,
            checkpoint_every,
        } => resume_run(dir, threads, quiet, checkpoint_every),
        Command::Validate {
            case,
            set,
            resolution,
        } => validate_case(case, set, resolution),
        Command::Pack {
            case,
            out,
            measure: None,
            threads,
            set,
        } => pack_case(case, out, threads, set),
        Command::Pack {
            case,
            measure: Some(file),
            threads,
            set,
            ..
        } => measure_packing(case, file, threads, set),
        Command::Repose(a) => repose_pile(a),
        Command::Info => {
            info::print_info();
            Ok(0)
        }
        Command::Bench { which } => bench::run(which, ranks()).context("benchmark").map(|_| 0),
    }
}
