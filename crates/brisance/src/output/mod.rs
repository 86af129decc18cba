//! The results folder: case.resolved.toml, energy.csv, sensors.csv, front.csv,
//! summary.json, VTK PolyData snapshots (.vtp) with a .pvd series, checkpoint.bin.

pub mod vtk;

use crate::case::Case;
use crate::solver::{Model, State};
use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const CHECKPOINT: &str = "checkpoint.bin";
const CHECKPOINT_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    pub version: u32,
    /// The resolved case, as TOML (floats round-trip exactly).
    pub case_toml: String,
    pub state: State,
}

pub struct Writer {
    pub dir: PathBuf,
    written: [usize; 3],
}

fn io<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
}

pub fn energy_columns(model: &Model) -> Vec<String> {
    let mut c: Vec<String> = ["time_s", "translational_J", "spin_J", "total_J"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for s in &model.species {
        c.push(format!("{}_translational_J", s.name));
        c.push(format!("{}_spin_J", s.name));
    }
    c.extend(
        ["outflow_J", "released_J", "ledger_residual"]
            .iter()
            .map(|s| s.to_string()),
    );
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
    head += &format!("# brisance {}\n", env!("CARGO_PKG_VERSION"));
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
    pub fn create(dir: &Path, model: &Model, force: bool) -> Result<Writer, String> {
        if dir.exists() && fs::read_dir(dir).map_err(io(dir))?.next().is_some() && !force {
            return Err(format!(
                "{} exists and is not empty: results are never overwritten silently (use --force)",
                dir.display()
            ));
        }
        fs::create_dir_all(dir.join("snapshots")).map_err(io(dir))?;
        let w = Writer {
            dir: dir.to_path_buf(),
            written: [0; 3],
        };
        let p = dir.join("case.resolved.toml");
        fs::write(&p, resolved_toml(model)?).map_err(io(&p))?;
        w.write_headers(model)?;
        Ok(w)
    }

    /// Reopen a results folder for a resumed run: histories are rewritten from the state.
    pub fn reopen(dir: &Path, model: &Model, state: &State) -> Result<Writer, String> {
        let mut w = Writer {
            dir: dir.to_path_buf(),
            written: [0; 3],
        };
        w.write_headers(model)?;
        w.append_histories(model, state)?;
        Ok(w)
    }

    fn write_headers(&self, model: &Model) -> Result<(), String> {
        let mut files = vec![
            ("energy.csv", energy_columns(model)),
            ("sensors.csv", sensor_columns(model)),
        ];
        if model.front.is_some() {
            files.push(("front.csv", front_columns()));
        }
        for (name, cols) in files {
            let p = self.dir.join(name);
            fs::write(&p, cols.join(",") + "\n").map_err(io(&p))?;
        }
        Ok(())
    }

    /// Append the history rows not yet written (and flush: a crash keeps them).
    pub fn append_histories(&mut self, model: &Model, state: &State) -> Result<(), String> {
        let sets: [(&str, &Vec<Vec<f64>>); 3] = [
            ("energy.csv", &state.energy_rows),
            ("sensors.csv", &state.sensor_rows),
            ("front.csv", &state.front_rows),
        ];
        for (k, (name, rows)) in sets.iter().enumerate() {
            if k == 2 && model.front.is_none() {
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

    pub fn snapshot(&self, model: &Model, state: &State) -> Result<String, String> {
        let name = format!("snapshots/particles_{:05}.vtp", state.snapshots.len());
        let p = self.dir.join(&name);
        let f = File::create(&p).map_err(io(&p))?;
        vtk::write_particles(BufWriter::new(f), model, state).map_err(io(&p))?;
        Ok(name)
    }

    pub fn write_series(&self, snaps: &[(f64, String)]) -> Result<(), String> {
        let p = self.dir.join("particles.pvd");
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in snaps {
            s += &format!(
                "    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
            );
        }
        s += "  </Collection>\n</VTKFile>\n";
        fs::write(&p, s).map_err(io(&p))
    }

    pub fn checkpoint(&self, model: &Model, state: &State) -> Result<(), String> {
        let cp = Checkpoint {
            version: CHECKPOINT_VERSION,
            case_toml: toml::to_string(&model.case).map_err(|e| e.to_string())?,
            state: state.clone(),
        };
        let tmp = self.dir.join("checkpoint.bin.tmp");
        let f = File::create(&tmp).map_err(io(&tmp))?;
        bincode::serialize_into(BufWriter::new(f), &cp).map_err(io(&tmp))?;
        let p = self.dir.join(CHECKPOINT);
        fs::rename(&tmp, &p).map_err(io(&p))
    }

    pub fn finish(&mut self, model: &Model, state: &State) -> Result<(), String> {
        self.append_histories(model, state)?;
        let p = self.dir.join("summary.json");
        let s = serde_json::to_string_pretty(&summary(model, state)).map_err(|e| e.to_string())?;
        fs::write(&p, s + "\n").map_err(io(&p))
    }
}

pub fn read_checkpoint(dir: &Path) -> Result<(Case, State), String> {
    let p = dir.join(CHECKPOINT);
    let f = File::open(&p).map_err(io(&p))?;
    let cp: Checkpoint = bincode::deserialize_from(std::io::BufReader::new(f)).map_err(io(&p))?;
    if cp.version != CHECKPOINT_VERSION {
        return Err(format!(
            "{}: checkpoint version {} is not supported (expected {CHECKPOINT_VERSION})",
            p.display(),
            cp.version
        ));
    }
    let case: Case =
        toml::from_str(&cp.case_toml).map_err(|e| format!("{}: stored case: {e}", p.display()))?;
    Ok((case, cp.state))
}

/// Headline numbers of a run.
pub fn summary(model: &Model, state: &State) -> serde_json::Value {
    let wall = state.timing.total();
    let front = state.last_front.map(|f| {
        serde_json::json!({
            "radius_m": f.radius,
            "peak_air_density_kg_m3": f.peak_air_density,
            "peak_air_density_radius_m": f.peak_air_density_radius,
            "peak_air_pressure": f.peak_air_pressure,
            "he_99_radius_m": if f.he_99_radius.is_finite() { serde_json::json!(f.he_99_radius) } else { serde_json::Value::Null },
        })
    });
    let phases: serde_json::Map<String, serde_json::Value> = state
        .timing
        .phases()
        .iter()
        .map(|(n, t)| (n.to_string(), serde_json::json!(t)))
        .collect();
    serde_json::json!({
        "brisance_version": env!("CARGO_PKG_VERSION"),
        "title": model.case.title,
        "model": match model.case.gas.model {
            crate::case::ExchangeModel::Pbm => "pbm".to_string(),
            crate::case::ExchangeModel::Cpm => format!("cpm-{:?}", model.case.gas.cpm_frame).to_lowercase(),
        },
        "end_time_s": state.t,
        "steps": state.step,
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
        "energy_drift": state.max_ledger_residual,
        "front": front,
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
pub fn timing_report(state: &State) -> String {
    let wall = state.timing.total();
    let mut s = String::from("timing\n");
    s += &format!("  wall time         {wall:>10.2} s\n");
    s += &format!("  steps             {:>10}\n", state.step);
    s += &format!(
        "  particle-steps/s  {:>10.3e}\n",
        per_second(state.particle_steps, wall)
    );
    s += &format!(
        "  collisions/s      {:>10.3e}\n",
        per_second(state.collisions, wall)
    );
    for (n, t) in state.timing.phases() {
        s += &format!(
            "  {n:<18}{:>9.1} %\n",
            if wall > 0.0 { 100.0 * t / wall } else { 0.0 }
        );
    }
    s
}
