//! The results folder: case.resolved.toml, energy.csv, sensors.csv, front.csv,
//! summary.json, VTK PolyData snapshots (.vtp) with a .pvd series, checkpoint.bin.

pub mod checkpoint;
pub mod vtk;

use crate::case::Case;
use crate::driver::Histories;
use crate::sim::{Model, Sim, SimState};
use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const CHECKPOINT: &str = "checkpoint.bin";
const CHECKPOINT_VERSION: u32 = 7;

#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    pub version: u32,
    /// The resolved case, as TOML (floats round-trip exactly).
    pub case_toml: String,
    pub sim: SimState,
    pub histories: Histories,
}

pub struct Writer {
    pub dir: PathBuf,
    written: [usize; 4],
}

fn io<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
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

/// Columns of nodes.csv: per shell part, the displacement of each named point, the
/// deflection of its reference point along the part's normal, the impulse the gas gave it
/// and, with sand, the impulse the sand gave it.
pub fn node_columns(sim: &Sim) -> Vec<String> {
    let mut c = vec!["time_s".to_string()];
    for b in &sim.shells {
        for (p, _) in &b.points {
            for k in ["x", "y", "z"] {
                c.push(format!("{}_{p}_u{k}_m", b.name));
            }
        }
        c.push(format!("{}_deflection_m", b.name));
        for k in ["x", "y", "z"] {
            c.push(format!("{}_impulse_{k}_Ns", b.name));
        }
        if sim.dem.is_some() {
            for k in ["x", "y", "z"] {
                c.push(format!("{}_dem_impulse_{k}_Ns", b.name));
            }
        }
    }
    c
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
    /// A new results folder. An existing non-empty folder is refused unless `force`.
    pub fn create(dir: &Path, sim: &Sim, hist: &Histories, force: bool) -> Result<Writer, String> {
        if dir.exists() && fs::read_dir(dir).map_err(io(dir))?.next().is_some() && !force {
            return Err(format!(
                "{} exists and is not empty: results are never overwritten silently (use --force)",
                dir.display()
            ));
        }
        fs::create_dir_all(dir.join("snapshots")).map_err(io(dir))?;
        let w = Writer {
            dir: dir.to_path_buf(),
            written: [0; 4],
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
            written: [0; 4],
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
        if !sim.shells.is_empty() {
            files.push(("nodes.csv", node_columns(sim)));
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
        let sets: [(&str, &Vec<Vec<f64>>); 4] = [
            ("energy.csv", &hist.energy_rows),
            ("sensors.csv", &hist.sensor_rows),
            ("front.csv", &hist.front_rows),
            ("nodes.csv", &hist.node_rows),
        ];
        for (k, (name, rows)) in sets.iter().enumerate() {
            if (k == 2 && model.front.is_none()) || (k == 3 && sim.shells.is_empty()) {
                continue;
            }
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

    /// The particles, every shell part and the spheres at this time, one file each; returns
    /// their names.
    pub fn snapshot(&self, sim: &Sim, index: usize) -> Result<Vec<String>, String> {
        let mut names = vec![format!("snapshots/particles_{index:05}.vtp")];
        let p = self.dir.join(&names[0]);
        let f = File::create(&p).map_err(io(&p))?;
        vtk::write_particles(BufWriter::new(f), &sim.model.species, &sim.gas.state, sim.t)
            .map_err(io(&p))?;
        for b in &sim.shells {
            let name = format!("snapshots/{}_{index:05}.vtp", b.name);
            let p = self.dir.join(&name);
            let f = File::create(&p).map_err(io(&p))?;
            vtk::write_shell(BufWriter::new(f), &b.part, sim.t).map_err(io(&p))?;
            names.push(name);
        }
        if let Some(d) = &sim.dem {
            let name = format!("snapshots/spheres_{index:05}.vtp");
            let p = self.dir.join(&name);
            let f = File::create(&p).map_err(io(&p))?;
            vtk::write_spheres(BufWriter::new(f), &d.part, sim.t).map_err(io(&p))?;
            names.push(name);
        }
        Ok(names)
    }

    /// The .pvd series: at each time, the particles (part 0), the shells (1, 2, ...) and
    /// the spheres (last).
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
        let cp = Checkpoint {
            version: CHECKPOINT_VERSION,
            case_toml,
            sim: sim.state(),
            histories: hist.clone(),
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

    pub fn finish(&mut self, sim: &Sim, hist: &Histories) -> Result<(), String> {
        self.append_histories(sim, hist)?;
        let p = self.dir.join("summary.json");
        let s = serde_json::to_string_pretty(&summary(sim, hist)).map_err(|e| e.to_string())?;
        fs::write(&p, s + "\n").map_err(io(&p))
    }
}

/// The checkpoint of a results folder, refused with a message naming the file if it is
/// damaged, of another version, or of another case than the folder's case.resolved.toml.
pub fn read_checkpoint(dir: &Path) -> Result<(Case, SimState, Histories), String> {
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
    Ok((case, cp.sim, cp.histories))
}

/// Headline numbers of a run.
pub fn summary(sim: &Sim, hist: &Histories) -> serde_json::Value {
    let model = &sim.model;
    let state = &sim.gas.state;
    let wall = sim.timing.total();
    let front = hist.last_front.map(|f| {
        serde_json::json!({
            "radius_m": f.radius,
            "peak_air_density_kg_m3": f.peak_air_density,
            "peak_air_density_radius_m": f.peak_air_density_radius,
            "peak_air_pressure": f.peak_air_pressure,
            "he_99_radius_m": if f.he_99_radius.is_finite() { serde_json::json!(f.he_99_radius) } else { serde_json::Value::Null },
        })
    });
    let shells: Vec<serde_json::Value> = sim
        .shells
        .iter()
        .map(|b| {
            let e = b.part.energies();
            serde_json::json!({
                "name": b.name,
                "center_max_deflection_m": b.max_deflection,
                "center_residual_deflection_m": b.deflection(),
                "plate_impulse_Ns": b.normal_impulse(),
                "plate_impulse_gas_Ns": crate::geometry::dot(b.impulse, b.normal).abs(),
                "plate_impulse_dem_Ns": crate::geometry::dot(b.dem_impulse, b.normal).abs(),
                "impulse_Ns": b.impulse,
                "held_impulse_gas_Ns": b.held_impulse,
                "dem_impulse_Ns": b.dem_impulse,
                "ring_down_period_s": b.measured_period,
                "plastic_work_J": e.plastic_work,
                "max_plastic_strain": b.part.element_plastic_strain().into_iter().fold(0.0, f64::max),
                "nodes": b.part.x.len(),
                "elements": b.part.mesh.quads.len(),
            })
        })
        .collect();
    let first = sim.shells.first();
    let phases: serde_json::Map<String, serde_json::Value> = sim
        .timing
        .phases()
        .iter()
        .map(|(n, t)| (n.to_string(), serde_json::json!(t)))
        .collect();
    serde_json::json!({
        "brisance_version": env!("CARGO_PKG_VERSION"),
        "brisance_commit": crate::COMMIT,
        "title": model.case.title,
        "model": match model.case.gas.model {
            crate::case::ExchangeModel::Pbm => "pbm".to_string(),
            crate::case::ExchangeModel::Cpm => format!("cpm-{:?}", model.case.gas.cpm_frame).to_lowercase(),
        },
        "end_time_s": sim.t,
        "steps": sim.step,
        "wall_time_s": wall,
        "particle_steps": state.particle_steps,
        "particle_steps_per_s": per_second(state.particle_steps, wall),
        "collisions": state.collisions,
        "collision_virial_J": state.collision_virial,
        "candidates": state.candidates,
        "saturated_candidates": state.saturated,
        "collisions_per_s": per_second(state.collisions, wall),
        "particles_final": state.particles.len(),
        "particles_removed": state.removed,
        "explosive_particles": model.derived.n_explosive,
        "air_particles": model.derived.n_air,
        "particle_mass_kg": model.derived.particle_mass_kg,
        "cell_size_m": model.derived.cell_size_m,
        "particles_injected": state.injected,
        "shells": shells,
        "energy_drift": hist.max_ledger_residual,
        "front": front,
        "center_max_deflection_m": first.map(|b| b.max_deflection),
        "center_residual_deflection_m": first.map(|b| b.deflection()),
        "plate_impulse_Ns": first.map(|b| b.normal_impulse()),
        "plate_impulse_gas_Ns": first.map(|b| crate::geometry::dot(b.impulse, b.normal).abs()),
        "plate_impulse_dem_Ns": first.map(|b| crate::geometry::dot(b.dem_impulse, b.normal).abs()),
        "dem": sim.dem.as_ref().map(|d| {
            let (pairs, walls) = d.part.contact_count();
            let mut dem = serde_json::json!({
                "spheres": d.part.len(),
                "sphere_density_kg_m3": d.sphere_density,
                "substeps": sim.dem_substeps,
                "sphere_steps": d.part.sphere_steps,
                "sphere_steps_per_s": per_second(d.part.sphere_steps, sim.timing.dem),
                "gas_impulse_Ns": d.gas_impulse,
                "contacts": pairs,
                "wall_contacts": walls,
                "neighbour_builds": d.part.neighbour_builds(),
                "gas_list_builds": sim.sphere_list_builds(),
            });
            // the sand the run started from: its file and the file's fingerprint
            dem["packing"] = serde_json::json!(model.case.dem.as_ref().and_then(|c| c.packing.clone()));
            dem["packing_fnv1a"] = serde_json::json!(format!("{:016x}", d.packing_fnv1a));
            dem
        }),
        "blast_over": sim.blast_over,
        "rung_down": sim.done,
        "shell_substeps": sim.shell_substeps,
        "timing_s": phases,
        "threads": rayon::current_num_threads(),
    })
}

fn per_second(count: u64, wall: f64) -> f64 {
    if wall > 0.0 {
        count as f64 / wall
    } else {
        0.0
    }
}

/// The timing block printed at the end of a run.
pub fn timing_report(sim: &Sim) -> String {
    let state = &sim.gas.state;
    let wall = sim.timing.total();
    let mut s = String::from("timing\n");
    s += &format!("  wall time         {wall:>10.2} s\n");
    s += &format!("  steps             {:>10}\n", sim.step);
    s += &format!(
        "  particle-steps/s  {:>10.3e}\n",
        per_second(state.particle_steps, wall)
    );
    s += &format!(
        "  collisions/s      {:>10.3e}\n",
        per_second(state.collisions, wall)
    );
    for (n, t) in sim.timing.phases() {
        s += &format!(
            "  {n:<18}{:>9.1} %\n",
            if wall > 0.0 { 100.0 * t / wall } else { 0.0 }
        );
    }
    s
}
