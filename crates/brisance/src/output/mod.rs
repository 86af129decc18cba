//! The results folder: case.resolved.toml, energy.csv, sensors.csv, front.csv, the parts'
//! history files (nodes.csv), summary.json, VTK PolyData snapshots (.vtp) with a .pvd series, checkpoint.bin.

pub mod checkpoint;
mod histories;

pub use histories::{part_columns, Histories, LedgerCheck};

use crate::case::Case;
use crate::model::Model;
use crate::part::HISTORY_FILES;
use crate::sim::{Sim, State};
use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const CHECKPOINT: &str = "checkpoint.bin";
const CHECKPOINT_VERSION: u32 = 9;

#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    pub version: u32,
    /// The resolved case, as TOML (floats round-trip exactly).
    pub case_toml: String,
    pub state: State,
    pub histories: Histories,
}

/// A checkpoint as written: the run's state and histories borrowed, not copied.
#[derive(Serialize)]
struct CheckpointRef<'a> {
    version: u32,
    case_toml: String,
    state: &'a State,
    histories: &'a Histories,
}

pub struct Writer {
    pub dir: PathBuf,
    /// Rows written of each history file, in the order `append_histories` lists them.
    written: Vec<usize>,
}

fn io<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
}

/// The files a run writes in its results folder, besides the parts' history files and
/// `snapshots/*.vtp`.
const RUN_FILES: [&str; 8] = [
    "case.resolved.toml",
    "energy.csv",
    "sensors.csv",
    "front.csv",
    "summary.json",
    "particles.pvd",
    CHECKPOINT,
    "checkpoint.bin.tmp",
];

/// Where rank `rank` writes its piece of the gas in the snapshot `index` of a run on
/// several ranks, relative to the results folder.
pub fn gas_piece_name(index: usize, rank: usize) -> String {
    // (`particles`: the gas part's `snapshot_name`)
    format!("snapshots/particles_{index:05}_{rank}.vtp")
}

/// Write this rank's piece of the gas (its particles; rank 0's also the explosive still
/// waiting) for the snapshot `index` into the results folder `dir`.
pub fn write_gas_piece(dir: &Path, sim: &Sim, index: usize) -> Result<(), String> {
    let path = dir.join(gas_piece_name(index, sim.rank()));
    let f = File::create(&path).map_err(io(&path))?;
    let mut w = BufWriter::new(f);
    let gas = &sim.gas().state;
    crate::vtk::write_particle_piece(&mut w, &sim.model.species, gas, sim.t(), sim.rank() == 0)
        .and_then(|_| w.flush())
        .map_err(io(&path))
}

/// Remove the files a run writes in `dir` (and the snapshots), nothing else.
fn clear_run_files(dir: &Path) -> Result<(), String> {
    for name in RUN_FILES.iter().chain(HISTORY_FILES) {
        let p = dir.join(name);
        if p.is_file() {
            fs::remove_file(&p).map_err(io(&p))?;
        }
    }
    let snaps = dir.join("snapshots");
    if snaps.is_dir() {
        for e in fs::read_dir(&snaps).map_err(io(&snaps))? {
            let p = e.map_err(io(&snaps))?.path();
            if p.is_file() && p.extension().is_some_and(|x| x == "vtp") {
                fs::remove_file(&p).map_err(io(&p))?;
            }
        }
    }
    Ok(())
}

/// Columns of energy.csv: time, the parts' energy terms, the ledger residual.
pub fn energy_columns(hist: &Histories) -> Vec<String> {
    let mut c = vec!["time_s".to_string()];
    c.extend(hist.energy_columns.iter().cloned());
    c.push("ledger_residual".into());
    c
}

pub fn sensor_columns(model: &Model) -> Vec<String> {
    let mut c = vec!["time_s".to_string()];
    for s in &model.sensors {
        c.push(format!("{}_force_N", s.name));
        c.push(format!("{}_pressure_Pa", s.name));
        c.push(format!("{}_impulse_Ns", s.name));
    }
    c
}

/// Columns of the parts' history file `file`: the time, then the columns of every part
/// that writes there (in nodes.csv a shell's named points, deflection and impulses).
pub fn part_file_columns(sim: &Sim, file: &str) -> Vec<String> {
    let mut c = vec!["time_s".to_string()];
    c.extend(part_columns(sim, file, true).names.unwrap_or_default());
    c
}

/// Whether any part has columns for the history file `file` (then the run writes it).
pub fn writes_part_file(sim: &Sim, file: &str) -> bool {
    !part_columns(sim, file, false).values.is_empty()
}

pub fn front_columns() -> Vec<String> {
    [
        "time_s",
        "radius_m",
        "peak_air_density_kg_m3",
        "he_99_radius_m",
        "peak_air_density_radius_m",
        "peak_air_pressure",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The resolved case as written to case.resolved.toml, with the derived numbers as comments.
pub fn resolved_toml(model: &Model) -> Result<String, String> {
    let body = toml::to_string(&model.case).map_err(|e| e.to_string())?;
    let d = &model.derived;
    let mut head = String::from("# brisance resolved case: every default filled in.\n");
    head += &format!("# brisance {}\n", crate::VERSION);
    head += &format!(
        "# derived: particle mass {:.6e} kg, {} explosive + {} air particles\n",
        d.particle_mass_kg, d.n_explosive, d.n_air
    );
    head += &format!(
        "# derived: explosive energy {:.6e} J; air volume {:.6e} m^3, energy {:.6e} J, pressure {:.6e} Pa, spacing {:.4e} m\n",
        d.explosive_energy, d.air_volume_m3, d.air_energy, d.air_pressure, d.air_spacing_m
    );
    head += &format!(
        "# derived: collision cells {:?}, edge {:.4e} m\n",
        d.cells, d.cell_size_m
    );
    for (n, m, dia) in &d.species {
        head += &format!(
            "# derived: species {n}: particle mass {m:.6e} kg, collision diameter {dia:.4e} m\n"
        );
    }
    for n in &d.notes {
        head += &format!("# derived: {n}\n");
    }
    for w in &d.warnings {
        head += &format!("# warning: {w}\n");
    }
    Ok(head + "\n" + &body)
}

fn csv_line(row: &[f64]) -> String {
    let mut s = String::new();
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        s += &format!("{v:.9e}");
    }
    s.push('\n');
    s
}

impl Writer {
    /// A new results folder. An existing non-empty folder is refused unless `force`, which
    /// first removes the files a run writes there (a later `resume` must not find the old
    /// run's checkpoint, nor its snapshots beside the new ones); other files are left.
    pub fn create(dir: &Path, sim: &Sim, hist: &Histories, force: bool) -> Result<Writer, String> {
        if dir.exists() && fs::read_dir(dir).map_err(io(dir))?.next().is_some() {
            if !force {
                return Err(format!(
                    "{} exists and is not empty: results are never overwritten silently (use --force)",
                    dir.display()
                ));
            }
            clear_run_files(dir)?;
        }
        fs::create_dir_all(dir.join("snapshots")).map_err(io(dir))?;
        let w = Writer {
            dir: dir.to_path_buf(),
            written: vec![],
        };
        let p = dir.join("case.resolved.toml");
        fs::write(&p, resolved_toml(&sim.model)?).map_err(io(&p))?;
        w.write_headers(sim, hist)?;
        Ok(w)
    }

    /// Reopen a results folder for a resumed run: histories are rewritten from the state.
    pub fn reopen(dir: &Path, sim: &Sim, hist: &Histories) -> Result<Writer, String> {
        let mut w = Writer {
            dir: dir.to_path_buf(),
            written: vec![],
        };
        w.write_headers(sim, hist)?;
        w.append_histories(sim, hist)?;
        Ok(w)
    }

    fn write_headers(&self, sim: &Sim, hist: &Histories) -> Result<(), String> {
        let model = &sim.model;
        let mut files = vec![
            ("energy.csv", energy_columns(hist)),
            ("sensors.csv", sensor_columns(model)),
        ];
        if model.front.is_some() {
            files.push(("front.csv", front_columns()));
        }
        for file in HISTORY_FILES.iter().filter(|f| writes_part_file(sim, f)) {
            files.push((file, part_file_columns(sim, file)));
        }
        for (name, cols) in files {
            let p = self.dir.join(name);
            fs::write(&p, cols.join(",") + "\n").map_err(io(&p))?;
        }
        Ok(())
    }

    /// Append the history rows not yet written (and flush: a crash keeps them).
    pub fn append_histories(&mut self, sim: &Sim, hist: &Histories) -> Result<(), String> {
        let model = &sim.model;
        let mut sets: Vec<(&str, &Vec<Vec<f64>>)> = vec![
            ("energy.csv", &hist.energy_rows),
            ("sensors.csv", &hist.sensor_rows),
        ];
        if model.front.is_some() {
            sets.push(("front.csv", &hist.front_rows));
        }
        for (file, rows) in HISTORY_FILES.iter().zip(&hist.part_rows) {
            if writes_part_file(sim, file) {
                sets.push((file, rows));
            }
        }
        self.written.resize(sets.len(), 0);
        for (k, (name, rows)) in sets.iter().enumerate() {
            if rows.len() > self.written[k] {
                let p = self.dir.join(name);
                let mut f = fs::OpenOptions::new()
                    .append(true)
                    .open(&p)
                    .map_err(io(&p))?;
                let mut s = String::new();
                for r in &rows[self.written[k]..] {
                    s += &csv_line(r);
                }
                f.write_all(s.as_bytes()).map_err(io(&p))?;
                self.written[k] = rows.len();
            }
        }
        Ok(())
    }

    /// Every part's snapshot at this time, one file each; returns their names. Under
    /// `ranks` ranks the gas's file is the partitioned `.pvtp` over the pieces the ranks
    /// wrote (`gas_piece`).
    pub fn snapshot(
        &self,
        sim: &Sim,
        index: usize,
        ranks: Option<usize>,
    ) -> Result<Vec<String>, String> {
        let mut names = vec![];
        for any in sim.parts() {
            let p = any.part();
            let Some(stem) = p.snapshot_name() else {
                continue;
            };
            let is_gas = matches!(any, crate::part::AnyPart::Gas(_));
            let partitioned = ranks.filter(|_| is_gas);
            let ext = if partitioned.is_some() { "pvtp" } else { "vtp" };
            let name = format!("snapshots/{stem}_{index:05}.{ext}");
            let path = self.dir.join(&name);
            let f = File::create(&path).map_err(io(&path))?;
            let mut w = BufWriter::new(f);
            match partitioned {
                Some(n) => {
                    let pieces: Vec<String> = (0..n)
                        .map(|r| gas_piece_name(index, r).replace("snapshots/", ""))
                        .collect();
                    crate::vtk::write_particle_pieces(&mut w, &pieces)
                }
                None => p.write_snapshot(&sim.model, sim.t(), &mut w),
            }
            .and_then(|_| w.flush())
            .map_err(io(&path))?;
            names.push(name);
        }
        Ok(names)
    }

    /// The .pvd series: at each time, the parts' snapshots in the order of the parts (the
    /// particles are part 0).
    pub fn write_series(&self, snaps: &[(f64, Vec<String>)]) -> Result<(), String> {
        let p = self.dir.join("particles.pvd");
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, files) in snaps {
            for (part, f) in files.iter().enumerate() {
                s += &format!(
                    "    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"{part}\" file=\"{f}\"/>\n"
                );
            }
        }
        s += "  </Collection>\n</VTKFile>\n";
        fs::write(&p, s).map_err(io(&p))
    }

    /// checkpoint.bin: the state in the checksummed frame of `checkpoint`, written to a
    /// temporary file and renamed, so that a crash leaves the previous checkpoint.
    pub fn checkpoint(&self, sim: &Sim, hist: &Histories) -> Result<(), String> {
        let case_toml = toml::to_string(&sim.model.case).map_err(|e| e.to_string())?;
        let fingerprint = checkpoint::fingerprint(&case_toml);
        let cp = CheckpointRef {
            version: CHECKPOINT_VERSION,
            case_toml,
            state: &sim.state,
            histories: hist,
        };
        let payload = bincode::serialize(&cp).map_err(|e| e.to_string())?;
        let header = checkpoint::header(CHECKPOINT_VERSION, fingerprint, &payload);
        let tmp = self.dir.join("checkpoint.bin.tmp");
        let mut f = BufWriter::new(File::create(&tmp).map_err(io(&tmp))?);
        f.write_all(&header).map_err(io(&tmp))?;
        f.write_all(&payload).map_err(io(&tmp))?;
        f.flush().map_err(io(&tmp))?;
        drop(f);
        let p = self.dir.join(CHECKPOINT);
        fs::rename(&tmp, &p).map_err(io(&p))
    }

    /// Flush the histories and write the summary (`complete`: the run reached its end, not
    /// a stop or an interruption).
    pub fn finish(&mut self, sim: &Sim, hist: &Histories, complete: bool) -> Result<(), String> {
        self.append_histories(sim, hist)?;
        let p = self.dir.join("summary.json");
        let s = serde_json::to_string_pretty(&summary(sim, hist, complete))
            .map_err(|e| e.to_string())?;
        fs::write(&p, s + "\n").map_err(io(&p))
    }
}

/// The checkpoint of a results folder, refused with a message naming the file if it is
/// damaged, of another version, or of another case than the folder's case.resolved.toml.
pub fn read_checkpoint(dir: &Path) -> Result<(Case, State, Histories), String> {
    let p = dir.join(CHECKPOINT);
    let bytes = fs::read(&p).map_err(io(&p))?;
    let resolved = dir.join("case.resolved.toml");
    let folder_case = checkpoint::resolved_case_fingerprint(&resolved)?;
    let frame = checkpoint::open(&bytes, CHECKPOINT_VERSION, folder_case)
        .map_err(|e| checkpoint::refusal(&p, &resolved, &e))?;
    let cp: Checkpoint =
        checkpoint::decode(frame.payload).map_err(|e| format!("{}: {e}", p.display()))?;
    if checkpoint::fingerprint(&cp.case_toml) != frame.fingerprint {
        return Err(format!(
            "{}: damaged: the stored case does not match the case fingerprint of the header",
            p.display()
        ));
    }
    if cp.version != CHECKPOINT_VERSION {
        return Err(format!(
            "{}: checkpoint version {} is not supported (expected {CHECKPOINT_VERSION})",
            p.display(),
            cp.version
        ));
    }
    let case: Case =
        toml::from_str(&cp.case_toml).map_err(|e| format!("{}: stored case: {e}", p.display()))?;
    Ok((case, cp.state, cp.histories))
}

/// Headline numbers of a run: the run's own, then each part's.
pub fn summary(sim: &Sim, hist: &Histories, complete: bool) -> serde_json::Value {
    let model = &sim.model;
    let stages = &sim.state.clock.stages;
    let wall = stages.total();
    let front = hist.last_front.map(|f| {
        serde_json::json!({
            "radius_m": f.radius,
            "peak_air_density_kg_m3": f.peak_air_density,
            "peak_air_density_radius_m": f.peak_air_density_radius,
            "peak_air_pressure": f.peak_air_pressure,
            "he_99_radius_m": if f.he_99_radius.is_finite() { serde_json::json!(f.he_99_radius) } else { serde_json::Value::Null },
        })
    });
    let phases: serde_json::Map<String, serde_json::Value> = stages
        .iter()
        .map(|(n, t)| (n.to_string(), serde_json::json!(t)))
        .collect();
    let serde_json::Value::Object(mut doc) = serde_json::json!({
        "brisance_version": env!("CARGO_PKG_VERSION"),
        "brisance_commit": crate::COMMIT,
        "title": model.case.title,
        "model": match model.case.gas.model {
            crate::case::ExchangeModel::Pbm => "pbm".to_string(),
            crate::case::ExchangeModel::Cpm => format!("cpm-{:?}", model.case.gas.cpm_frame).to_lowercase(),
        },
        "complete": complete,
        "end_time_s": sim.t(),
        "steps": sim.step(),
        "wall_time_s": wall,
        "energy_drift": hist.max_ledger_residual,
        "front": front,
        "blast_over": sim.state.clock.blast_over,
        "rung_down": sim.state.clock.done,
        "timing_s": phases,
        "threads": rayon::current_num_threads(),
    }) else {
        unreachable!("a JSON object")
    };
    for p in sim.parts() {
        let p = p.part();
        p.summary(model, &mut doc, stages.get(p.stage()), wall);
    }
    if let Some(dem) = doc.get_mut("dem") {
        dem["gas_list_builds"] = serde_json::json!(sim.sphere_list_builds());
    }
    serde_json::Value::Object(doc)
}

/// The timing block printed at the end of a run.
pub fn timing_report(sim: &Sim) -> String {
    let state = &sim.gas().state;
    let stages = &sim.state.clock.stages;
    let wall = stages.total();
    let per_second = |count: u64| {
        if wall > 0.0 {
            count as f64 / wall
        } else {
            0.0
        }
    };
    let mut s = String::from("timing\n");
    s += &format!("  wall time         {wall:>10.2} s\n");
    s += &format!("  steps             {:>10}\n", sim.step());
    s += &format!(
        "  particle-steps/s  {:>10.3e}\n",
        per_second(state.particle_steps)
    );
    s += &format!(
        "  collisions/s      {:>10.3e}\n",
        per_second(state.collisions)
    );
    for (n, t) in stages.iter() {
        s += &format!(
            "  {n:<18}{:>9.1} %\n",
            if wall > 0.0 { 100.0 * t / wall } else { 0.0 }
        );
    }
    s
}

/// `comm_stats.json` of a run on several ranks: what each rank sent to the others, by phase
/// of the run, in all and per step of this process (docs/parallel.md, "What each step
/// sends"). `ranks` is every rank's log, in rank order.
pub fn comm_stats(
    ranks: &[crate::parallel::CommLog],
    steps: u64,
    threads: usize,
) -> serde_json::Value {
    use crate::parallel::CommStats;
    use serde_json::json;
    let per_step = |x: u64| {
        if steps > 0 {
            x as f64 / steps as f64
        } else {
            0.0
        }
    };
    let entry = |s: &CommStats| {
        json!({
            "bytes_sent": s.bytes_sent,
            "messages": s.messages,
            "collectives": s.collectives,
            "bytes_sent_per_step": per_step(s.bytes_sent),
            "messages_per_step": per_step(s.messages),
            "collectives_per_step": per_step(s.collectives),
        })
    };
    let rows: Vec<serde_json::Value> = ranks
        .iter()
        .enumerate()
        .map(|(r, log)| {
            let mut total = CommStats::default();
            let mut phases = serde_json::Map::new();
            for (name, s) in &log.phases {
                total.add(s);
                phases.insert(name.clone(), entry(s));
            }
            json!({ "rank": r, "total": entry(&total), "phases": phases })
        })
        .collect();
    json!({
        "ranks": ranks.len(),
        "threads_per_rank": threads,
        "steps": steps,
        "per_rank": rows,
    })
}
