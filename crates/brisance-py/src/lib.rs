//! `brisance._brisance`: the engine for Python. A run is driven as by the `brisance`
//! command; the histories come back as numpy columns.

// pyo3 0.22 macros trip this lint on every `PyResult` return.
#![allow(clippy::useless_conversion)]

use brisance::driver::Ending;
use brisance::output;
use brisance::{CaseError, Driver, Overrides};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// What a finished run hands back, in plain Rust data (built without the GIL).
struct Outcome {
    energy: (Vec<String>, Vec<Vec<f64>>),
    sensors: (Vec<String>, Vec<Vec<f64>>),
    front: Option<(Vec<String>, Vec<Vec<f64>>)>,
    /// The parts' history files, by file stem (`nodes`), each written or not.
    parts: Vec<(String, (Vec<String>, Vec<Vec<f64>>))>,
    summary: String,
    resolved_case: String,
    dir: Option<PathBuf>,
}

/// Why a run did not finish, mapped to a Python exception type afterwards.
enum Failure {
    Case(String),
    Io(String),
    Run(String),
    /// What a signal handler raised (KeyboardInterrupt) during the run.
    Signal(PyErr),
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        match f {
            Failure::Case(m) => PyValueError::new_err(m),
            Failure::Io(m) => PyOSError::new_err(m),
            Failure::Run(m) => PyRuntimeError::new_err(m),
            Failure::Signal(e) => e,
        }
    }
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Failure> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(Failure::Case("threads must be >= 1".into()));
        }
        b = b.num_threads(n);
    }
    b.build().map_err(|e| Failure::Run(e.to_string()))
}

/// JSON case (from a Python dict) to TOML text. A null means "not given".
fn json_to_toml(v: &serde_json::Value, path: &str) -> Result<Option<toml::Value>, String> {
    use serde_json::Value as J;
    Ok(Some(match v {
        J::Null => return Ok(None),
        J::Bool(b) => toml::Value::Boolean(*b),
        J::Number(n) => {
            if let Some(i) = n.as_i64() {
                toml::Value::Integer(i)
            } else if let Some(f) = n.as_f64() {
                toml::Value::Float(f)
            } else {
                return Err(format!("key `{path}`: number {n} is out of range"));
            }
        }
        J::String(s) => toml::Value::String(s.clone()),
        J::Array(a) => {
            let mut out = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                let p = format!("{path}.{i}");
                match json_to_toml(x, &p)? {
                    Some(t) => out.push(t),
                    None => return Err(format!("key `{p}`: None is not allowed in a list")),
                }
            }
            toml::Value::Array(out)
        }
        J::Object(o) => {
            let mut t = toml::map::Map::new();
            for (k, x) in o {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                if let Some(y) = json_to_toml(x, &p)? {
                    t.insert(k.clone(), y);
                }
            }
            toml::Value::Table(t)
        }
    }))
}

fn case_error(e: CaseError, from_dict: bool) -> Failure {
    // Line numbers of a dict case would point into generated TOML: leave them out.
    let e = if from_dict {
        CaseError { line: None, ..e }
    } else {
        e
    };
    Failure::Case(e.to_string())
}

fn dict_case_text(json: &str) -> Result<String, Failure> {
    let v: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| Failure::Case(format!("<dict>: not a JSON case: {e}")))?;
    if !v.is_object() {
        return Err(Failure::Case("<dict>: the case must be a dict".into()));
    }
    let t = json_to_toml(&v, "")
        .map_err(|m| Failure::Case(format!("<dict>: {m}")))?
        .unwrap_or(toml::Value::Table(Default::default()));
    toml::to_string(&t).map_err(|e| Failure::Case(format!("<dict>: {e}")))
}

fn collect(d: &Driver, dir: Option<PathBuf>, complete: bool) -> Result<Outcome, Failure> {
    let m = &d.sim.model;
    let s = &d.hist;
    Ok(Outcome {
        energy: (output::energy_columns(s), s.energy_rows.clone()),
        sensors: (output::sensor_columns(m), s.sensor_rows.clone()),
        front: m
            .front
            .as_ref()
            .map(|_| (output::front_columns(), s.front_rows.clone())),
        parts: brisance::part::HISTORY_FILES
            .iter()
            .map(|f| {
                let stem = f.trim_end_matches(".csv").to_string();
                let rows = s.part_file_rows(f).to_vec();
                (stem, (output::part_file_columns(&d.sim, f), rows))
            })
            .collect(),
        summary: serde_json::to_string(&output::summary(&d.sim, s, complete))
            .map_err(|e| Failure::Run(e.to_string()))?,
        resolved_case: output::resolved_toml(m).map_err(Failure::Run)?,
        dir,
    })
}

fn drive(sim: &mut Driver) -> Result<Ending, Failure> {
    sim.run(&mut |_| {}).map_err(|e| match e {
        brisance::RunError::Io(_) => Failure::Io(e.to_string()),
        _ => Failure::Run(e.to_string()),
    })
}

/// Do `work` (a run, given the flag that stops it) in another thread while this one runs
/// Python's signal handlers every 50 ms. They run only on Python's main thread with the
/// GIL, which the run does not hold; a KeyboardInterrupt (Ctrl-C) raised there sets the
/// flag, so the run stops after its step as the command line's SIGINT stops it (histories
/// flushed, a checkpoint written), and the exception is raised when it has.
fn watched<R: Send>(
    work: impl FnOnce(Arc<AtomicBool>) -> Result<R, Failure> + Send,
) -> Result<R, Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    std::thread::scope(|scope| {
        let run = scope.spawn(move || work(flag));
        let mut raised = None;
        while !run.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(50));
            if raised.is_none() {
                if let Err(e) = Python::with_gil(|py| py.check_signals()) {
                    raised = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            }
        }
        let r = run
            .join()
            .unwrap_or_else(|_| Err(Failure::Run("the run panicked".into())));
        match raised {
            Some(e) => Err(Failure::Signal(e)),
            None => r,
        }
    })
}

fn columns<'py>(
    py: Python<'py>,
    (names, rows): (Vec<String>, Vec<Vec<f64>>),
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new_bound(py);
    for (j, name) in names.iter().enumerate() {
        let col: Vec<f64> = rows
            .iter()
            .map(|r| r.get(j).copied().unwrap_or(f64::NAN))
            .collect();
        d.set_item(name, col.into_pyarray_bound(py))?;
    }
    Ok(d)
}

fn to_python(py: Python<'_>, o: Outcome) -> PyResult<PyObject> {
    let d = PyDict::new_bound(py);
    d.set_item("energy", columns(py, o.energy)?)?;
    d.set_item("sensors", columns(py, o.sensors)?)?;
    match o.front {
        Some(f) => d.set_item("front", columns(py, f)?)?,
        None => d.set_item("front", PyDict::new_bound(py))?,
    }
    for (stem, table) in o.parts {
        d.set_item(stem, columns(py, table)?)?;
    }
    let summary = py
        .import_bound("json")?
        .call_method1("loads", (o.summary,))?;
    d.set_item("summary", summary)?;
    d.set_item("resolved_case", o.resolved_case)?;
    d.set_item("dir", o.dir.map(|p| p.display().to_string()))?;
    Ok(d.into_any().unbind())
}

fn check_interval(c: f64) -> Result<(), Failure> {
    if c > 0.0 && c.is_finite() {
        Ok(())
    } else {
        Err(Failure::Case(format!(
            "checkpoint_every = {c} is not allowed: must be > 0 s"
        )))
    }
}

/// Run a case (a file, or a JSON text of a case dict); write a results folder when `out`
/// is given. Returns the histories, the summary and the resolved case.
#[pyfunction]
#[pyo3(signature = (case_path=None, case_json=None, out=None, threads=None, set=vec![], resolution=None, force=false, checkpoint_every=None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    case_path: Option<PathBuf>,
    case_json: Option<String>,
    out: Option<PathBuf>,
    threads: Option<usize>,
    set: Vec<String>,
    resolution: Option<f64>,
    force: bool,
    checkpoint_every: Option<f64>,
) -> PyResult<PyObject> {
    let outcome = py.allow_threads(move || -> Result<Outcome, Failure> {
        let ov = Overrides { set, resolution };
        let case = match (&case_path, &case_json) {
            (Some(p), None) => brisance::load_file(p, &ov).map_err(|e| case_error(e, false))?,
            (None, Some(j)) => {
                let text = dict_case_text(j)?;
                brisance::load_str(&text, "<dict>", &ov).map_err(|e| case_error(e, true))?
            }
            _ => {
                return Err(Failure::Case(
                    "give exactly one of case_path and case_json".into(),
                ))
            }
        };
        if let Some(c) = checkpoint_every {
            if out.is_none() {
                return Err(Failure::Case(
                    "checkpoint_every needs a results folder (out)".into(),
                ));
            }
            check_interval(c)?;
        }
        let pool = pool(threads)?;
        watched(|stop| {
            pool.install(|| {
                let mut sim = match &out {
                    Some(dir) => Driver::open(&case, dir, force),
                    None => Driver::new(&case),
                }
                .map_err(|e| match e {
                    brisance::RunError::Io(m) => Failure::Io(m),
                    e => Failure::Run(e.to_string()),
                })?;
                sim.set_stop_flag(stop);
                sim.checkpoint_every = checkpoint_every;
                let ending = drive(&mut sim)?;
                collect(&sim, out.clone(), ending == Ending::Complete)
            })
        })
    })?;
    to_python(py, outcome)
}

/// Continue a run from the checkpoint in its results folder.
#[pyfunction]
#[pyo3(signature = (dir, threads=None, checkpoint_every=None))]
fn resume(
    py: Python<'_>,
    dir: PathBuf,
    threads: Option<usize>,
    checkpoint_every: Option<f64>,
) -> PyResult<PyObject> {
    let outcome = py.allow_threads(move || -> Result<Outcome, Failure> {
        let pool = pool(threads)?;
        watched(|stop| {
            pool.install(|| {
                let mut sim = Driver::resume(&dir).map_err(|e| match e {
                    brisance::RunError::Io(m) => Failure::Io(m),
                    e => Failure::Run(e.to_string()),
                })?;
                if let Some(c) = checkpoint_every {
                    check_interval(c)?;
                }
                sim.set_stop_flag(stop);
                sim.checkpoint_every = checkpoint_every;
                let ending = drive(&mut sim)?;
                collect(&sim, Some(dir.clone()), ending == Ending::Complete)
            })
        })
    })?;
    to_python(py, outcome)
}

/// The `brisance` command line, for the console script that `pip install` puts on the
/// PATH: returns the exit status.
#[pyfunction]
fn main(py: Python<'_>, args: Vec<String>) -> i32 {
    py.allow_threads(move || brisance_cli::main_status(args))
}

#[pymodule]
fn _brisance(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(main, m)?)?;
    Ok(())
}
