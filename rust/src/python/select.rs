//! `EnergyModel.select`: converts the arrays, runs the core selection with the GIL released (on
//! a pool of `threads` when asked), and returns the result as a dict of numpy arrays; the same
//! into caller-owned arrays (`select_into`), and the per-scenario aggregate (`select_aggregate`).

use numpy::ndarray::{Dimension, Ix1, Ix2};
use numpy::{
    Element, IntoPyArray, PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1,
    PyReadonlyArray2, PyReadwriteArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::{slice, Int, OrRaise};
use super::{run_cancellable, thread_pool};
use crate::aggregate::{self, AggregateOptions, Scenarios};
use crate::assign::Assignment;
use crate::energy::EnergyModel;
use crate::error::{threads_arg, Cancel, CoreError};
use crate::select::assigned::{select_assigned_out, Paths};
use crate::select::{self, Mode, Objective, Options, OutBuffers, Services};

/// From this many values computed (services, or services x drones with `drone_energy`), a
/// selection runs cancellable (Ctrl-C stops it); below, it runs in place (no thread hop).
const CANCELLABLE_FROM: usize = 1 << 18;

type Arrays<'a, 'py> = (
    &'a PyReadonlyArray1<'py, f64>,
    &'a PyReadonlyArray1<'py, f64>,
    &'a PyReadonlyArray1<'py, i64>,
);

/// The arguments every selection binding shares, checked: mode, objective, the parallel
/// threshold (>= 0) and the thread count (1 to MAX_THREADS, or None).
fn run_args(
    py: Python<'_>,
    (mode, objective): (&str, &str),
    parallel_threshold: Int,
    threads: Option<Int>,
) -> PyResult<(Mode, Objective, usize, Option<usize>)> {
    let parallel_threshold = parallel_threshold
        .0
        .to_count("parallel_threshold", 0, usize::MAX, false)
        .or_raise(py)?;
    let threads = threads_arg(threads.map(|t| t.0)).or_raise(py)?;
    let mode = Mode::parse(mode).or_raise(py)?;
    let objective = Objective::parse(objective).or_raise(py)?;
    Ok((mode, objective, parallel_threshold, threads))
}

pub(super) fn select<'py>(
    py: Python<'py>,
    model: &EnergyModel,
    (length_m, wind_speed, wind_dir): Arrays<'_, 'py>,
    (mode, objective, assignment): (&str, &str, &str),
    drone_energy: bool,
    parallel_threshold: Int,
    threads: Option<Int>,
) -> PyResult<Bound<'py, PyDict>> {
    let (mode, objective, parallel_threshold, threads) =
        run_args(py, (mode, objective), parallel_threshold, threads)?;
    let assignment = Assignment::parse(assignment).or_raise(py)?;
    let dirs = slice(py, "wind_dir", wind_dir)?;
    let services = Services {
        length_m: slice(py, "length_m", length_m)?,
        wind_mps: slice(py, "wind_speed", wind_speed)?,
        wind_dir: dirs,
    };
    let opts = Options {
        mode,
        objective,
        drone_energy,
        parallel_threshold,
    };
    let n = services.length_m.len();
    let pool = match threads {
        // Below the threshold the run is sequential and needs no pool.
        Some(k) if n >= parallel_threshold => Some(thread_pool(py, k)?),
        _ => None,
    };
    let values = if drone_energy || assignment == Assignment::Best {
        n.saturating_mul(model.n_drones())
    } else {
        n
    };
    // The outputs are numpy arrays, uninitialised (the kernel writes every entry, in parallel,
    // so first touch is spread over the threads) and from numpy's allocator, which asks for
    // transparent huge pages on large arrays as for any numpy array: 66,000 page faults fewer at
    // 10M services than a Rust Vec (measured: 3,000 against 66,000 minor faults).
    let sel = unsafe { PyArray1::<bool>::new(py, n, false) };
    let frm = unsafe { PyArray1::<i8>::new(py, n, false) };
    let en = unsafe { PyArray1::<f64>::new(py, n, false) };
    let rsn = unsafe { PyArray1::<u8>::new(py, n, false) };
    let wf = unsafe { PyArray1::<f64>::new(py, n, false) };
    let mr = unsafe { PyArray1::<f64>::new(py, n, false) };
    let nd = model.n_drones();
    let de = drone_energy.then(|| unsafe { PyArray2::<f64>::new(py, [n, nd], false) });
    let best = assignment == Assignment::Best;
    let asg = best.then(|| unsafe { PyArray2::<i8>::new(py, [n, nd], false) });
    let buffers = select::Out {
        len: n,
        selected: Some(unsafe { slots(&sel) }),
        formation: Some(unsafe { slots(&frm) }),
        energy_j: Some(unsafe { slots(&en) }),
        reason: Some(unsafe { slots(&rsn) }),
        worst_fraction: Some(unsafe { slots(&wf) }),
        min_reserve_j: Some(unsafe { slots(&mr) }),
        drone_energy_j: de.as_ref().map(|a| unsafe { slots(a) }),
        identity: None,
    };
    let rows = asg.as_ref().map(|a| unsafe { slots(a) });
    let paths = (assignment, Paths::ALL);
    let result = if values >= CANCELLABLE_FROM {
        run_cancellable(py, pool.as_deref(), |cancel| {
            select_assigned_out(model, &services, &opts, paths, buffers, rows, cancel)
        })?
    } else {
        py.detach(|| {
            let cancel = Cancel::new();
            let run =
                || select_assigned_out(model, &services, &opts, paths, buffers, rows, &cancel);
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        })
    };
    // on an error the arrays (never initialised in full) are dropped unread
    let fixed = result.or_raise(py)?;
    let out = PyDict::new(py);
    out.set_item("selected", sel)?;
    out.set_item("formation", frm)?;
    out.set_item("energy_j", en)?;
    out.set_item("reason", rsn)?;
    out.set_item("worst_fraction", wf)?;
    out.set_item("min_reserve_j", mr)?;
    if let Some(de) = de {
        out.set_item("drone_energy_j", de)?;
    }
    if let Some(a) = asg {
        out.set_item("assignment", a)?;
    }
    if let Some(fc) = fixed {
        set_fixed(&out, &fc)?;
    }
    Ok(out)
}

/// The data of a fresh C-contiguous array that nothing else refers to yet, as slots to write.
///
/// # Safety
/// `a` must be C-contiguous, outlive `'a`, and not be accessed otherwise while the slice lives.
unsafe fn slots<'a, T: Element, D: Dimension>(
    a: &Bound<'_, PyArray<T, D>>,
) -> &'a mut [std::mem::MaybeUninit<T>] {
    let (data, len) = (a.data(), a.len());
    // SAFETY: the array owns `len` elements of T, contiguous from `data` (fresh from
    // PyArray::new); MaybeUninit slots are valid for any content; the caller has the only access.
    unsafe { std::slice::from_raw_parts_mut(data as *mut std::mem::MaybeUninit<T>, len) }
}

/// An `out` buffer that is not usable: InputError(arg="out").
fn bad_out(py: Python<'_>, message: String) -> PyErr {
    super::errors::to_py(
        py,
        CoreError::BadParameter {
            arg: "out",
            index: None,
            message,
        },
    )
}

/// The names `select_into` accepts in `out`.
const OUT_NAMES: [&str; 8] = [
    "selected",
    "formation",
    "energy_j",
    "reason",
    "worst_fraction",
    "min_reserve_j",
    "drone_energy_j",
    "assignment",
];

/// `out[name]` borrowed for writing: a writable array of `T` with `ndim` dimensions (else
/// InputError naming `out`); None when `out` has no such key.
fn out_array<'py, T: Element, D: Dimension>(
    py: Python<'py>,
    out: &Bound<'py, PyDict>,
    name: &str,
    dtype: &str,
) -> PyResult<Option<PyReadwriteArray<'py, T, D>>> {
    let Some(v) = out.get_item(name)? else {
        return Ok(None);
    };
    let ndim = if matches!(name, "drone_energy_j" | "assignment") {
        2
    } else {
        1
    };
    let a = v.cast::<PyArray<T, D>>().map_err(|_| {
        bad_out(
            py,
            format!("{name} must be a {ndim}-D numpy array of {dtype}"),
        )
    })?;
    let rw = a.try_readwrite().map_err(|e| {
        let why = match e {
            numpy::BorrowError::NotWriteable => "is not writable".to_string(),
            numpy::BorrowError::AlreadyBorrowed => {
                "shares memory with an input or another out array".to_string()
            }
            other => other.to_string(),
        };
        bad_out(py, format!("{name} {why}"))
    })?;
    Ok(Some(rw))
}

/// A buffer's data, or InputError naming `out` when it is not C-contiguous.
fn out_slice<'a, T: Element, D: Dimension>(
    py: Python<'_>,
    a: &'a mut Option<PyReadwriteArray<'_, T, D>>,
    name: &str,
) -> PyResult<Option<&'a mut [T]>> {
    match a {
        None => Ok(None),
        Some(a) => a
            .as_slice_mut()
            .map(Some)
            .map_err(|_| bad_out(py, format!("{name} is not C-contiguous"))),
    }
}

/// The Fixed choice as `fixed_*` items of `d`.
fn set_fixed(d: &Bound<'_, PyDict>, fc: &select::FixedChoice) -> PyResult<()> {
    d.set_item("fixed_formation", fc.formation)?;
    d.set_item("fixed_wind_speed", fc.wind_mps)?;
    d.set_item("fixed_wind_dir", fc.wind_dir)?;
    d.set_item("fixed_length_m", fc.length_m)?;
    Ok(())
}

/// `EnergyModel.select_into`: the selection into the arrays of `out` (only the outputs it
/// holds are computed and written), GIL released. Returns the `fixed_*` items (Fixed only).
pub(super) fn select_into<'py>(
    py: Python<'py>,
    model: &EnergyModel,
    (length_m, wind_speed, wind_dir): Arrays<'_, 'py>,
    (mode, objective, assignment): (&str, &str, &str),
    out: &Bound<'py, PyDict>,
    parallel_threshold: Int,
    threads: Option<Int>,
) -> PyResult<Bound<'py, PyDict>> {
    let (mode, objective, parallel_threshold, threads) =
        run_args(py, (mode, objective), parallel_threshold, threads)?;
    let assignment = Assignment::parse(assignment).or_raise(py)?;
    for key in out.keys() {
        let k: String = key
            .extract()
            .map_err(|_| bad_out(py, "keys must be output names (str)".to_string()))?;
        if !OUT_NAMES.contains(&k.as_str()) {
            return Err(bad_out(
                py,
                format!("unknown output {k:?}; expected some of {OUT_NAMES:?}"),
            ));
        }
    }
    let services = Services {
        length_m: slice(py, "length_m", length_m)?,
        wind_mps: slice(py, "wind_speed", wind_speed)?,
        wind_dir: slice(py, "wind_dir", wind_dir)?,
    };
    let n = services.length_m.len();
    let mut sel = out_array::<bool, Ix1>(py, out, "selected", "bool")?;
    let mut frm = out_array::<i8, Ix1>(py, out, "formation", "int8")?;
    let mut en = out_array::<f64, Ix1>(py, out, "energy_j", "float64")?;
    let mut rsn = out_array::<u8, Ix1>(py, out, "reason", "uint8")?;
    let mut wf = out_array::<f64, Ix1>(py, out, "worst_fraction", "float64")?;
    let mut mr = out_array::<f64, Ix1>(py, out, "min_reserve_j", "float64")?;
    let mut de = out_array::<f64, Ix2>(py, out, "drone_energy_j", "float64")?;
    let mut asg = out_array::<i8, Ix2>(py, out, "assignment", "int8")?;
    let rows_shape = |name: &str, shape: &[usize]| -> PyResult<()> {
        if shape != [n, model.n_drones()] {
            return Err(bad_out(
                py,
                format!(
                    "{name} has shape {shape:?}, expected [{n}, {}] (services, drones)",
                    model.n_drones()
                ),
            ));
        }
        Ok(())
    };
    if let Some(a) = &de {
        rows_shape("drone_energy_j", a.shape())?;
    }
    if let Some(a) = &asg {
        rows_shape("assignment", a.shape())?;
        if assignment != Assignment::Best {
            return Err(bad_out(
                py,
                "assignment rows are written with assignment='best' only".to_string(),
            ));
        }
    }
    let buffers = OutBuffers {
        selected: out_slice(py, &mut sel, "selected")?,
        formation: out_slice(py, &mut frm, "formation")?,
        energy_j: out_slice(py, &mut en, "energy_j")?,
        reason: out_slice(py, &mut rsn, "reason")?,
        worst_fraction: out_slice(py, &mut wf, "worst_fraction")?,
        min_reserve_j: out_slice(py, &mut mr, "min_reserve_j")?,
        drone_energy_j: out_slice(py, &mut de, "drone_energy_j")?,
        assignment: out_slice(py, &mut asg, "assignment")?,
    };
    let values = if buffers.drone_energy_j.is_some() || assignment == Assignment::Best {
        n.saturating_mul(model.n_drones())
    } else {
        n
    };
    let opts = Options {
        mode,
        objective,
        drone_energy: buffers.drone_energy_j.is_some(),
        parallel_threshold,
    };
    let pool = match threads {
        Some(k) if n >= parallel_threshold => Some(thread_pool(py, k)?),
        _ => None,
    };
    let result = if values >= CANCELLABLE_FROM {
        run_cancellable(py, pool.as_deref(), |cancel| {
            select::select_into_assigned(model, &services, &opts, assignment, buffers, cancel)
        })?
    } else {
        py.detach(|| {
            let cancel = crate::error::Cancel::new();
            let run = || {
                select::select_into_assigned(model, &services, &opts, assignment, buffers, &cancel)
            };
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        })
    };
    let fixed = result.or_raise(py)?;
    let d = PyDict::new(py);
    if let Some(fc) = fixed {
        set_fixed(&d, &fc)?;
    }
    Ok(d)
}

/// `EnergyModel.select_aggregate`: per-scenario counts and totals over `[S, n]` winds, GIL
/// released, cancellable on large inputs.
#[allow(clippy::too_many_arguments)]
pub(super) fn select_aggregate<'py>(
    py: Python<'py>,
    model: &EnergyModel,
    length_m: &PyReadonlyArray1<'py, f64>,
    wind_speed: &PyReadonlyArray2<'py, f64>,
    wind_dir: &PyReadonlyArray2<'py, i64>,
    (mode, objective, extremes): (&str, &str, bool),
    parallel_threshold: Int,
    threads: Option<Int>,
) -> PyResult<Bound<'py, PyDict>> {
    let (mode, objective, parallel_threshold, threads) =
        run_args(py, (mode, objective), parallel_threshold, threads)?;
    let length = slice(py, "length_m", length_m)?;
    let n = length.len();
    let (s_shape, d_shape) = (wind_speed.shape().to_vec(), wind_dir.shape().to_vec());
    for (arg, shape) in [("wind_speed", &s_shape), ("wind_dir", &d_shape)] {
        if shape[1] != n || shape != &s_shape {
            return Err(super::errors::to_py(
                py,
                CoreError::BadParameter {
                    arg,
                    index: None,
                    message: format!(
                        "has shape {shape:?}, expected [{}, {n}] (scenarios, services; \
                         wind_speed and wind_dir of one shape)",
                        s_shape[0]
                    ),
                },
            ));
        }
    }
    let not_contiguous = |arg| super::errors::to_py(py, CoreError::NotContiguous { arg });
    let sc = Scenarios {
        length_m: length,
        wind_mps: wind_speed
            .as_slice()
            .map_err(|_| not_contiguous("wind_speed"))?,
        wind_dir: wind_dir
            .as_slice()
            .map_err(|_| not_contiguous("wind_dir"))?,
        n_scenarios: s_shape[0],
    };
    let opts = AggregateOptions {
        mode,
        objective,
        parallel_threshold,
        extremes,
    };
    let total = sc.n_scenarios.saturating_mul(n);
    let pool = match threads {
        Some(k) if total >= parallel_threshold => Some(thread_pool(py, k)?),
        _ => None,
    };
    let result = if total >= CANCELLABLE_FROM {
        run_cancellable(py, pool.as_deref(), |cancel| {
            aggregate::aggregate_cancellable(model, &sc, &opts, cancel)
        })?
    } else {
        py.detach(|| match &pool {
            Some(p) => p.install(|| aggregate::aggregate(model, &sc, &opts)),
            None => aggregate::aggregate(model, &sc, &opts),
        })
    };
    let a = result.or_raise(py)?;
    let (ns, nf) = (a.n_scenarios, a.n_formations);
    let counts = |v: Vec<u64>, cols: usize| -> PyResult<Bound<'py, PyArray2<i64>>> {
        let v: Vec<i64> = v.into_iter().map(|c| c as i64).collect();
        v.into_pyarray(py).reshape([ns, cols])
    };
    let d = PyDict::new(py);
    d.set_item("reason_count", counts(a.reason_count, 3)?)?;
    d.set_item("formation_count", counts(a.formation_count, nf)?)?;
    d.set_item(
        "selected_formation_count",
        counts(a.selected_formation_count, nf)?,
    )?;
    d.set_item("selected_energy_j", a.selected_energy_j.into_pyarray(py))?;
    if extremes {
        d.set_item("worst_fraction_max", a.worst_fraction_max.into_pyarray(py))?;
        d.set_item("min_reserve_min_j", a.min_reserve_min_j.into_pyarray(py))?;
    }
    if let Some(f) = a.fixed {
        let col_i = |g: fn(&select::FixedChoice) -> i64| f.iter().map(g).collect::<Vec<_>>();
        let col_f = |g: fn(&select::FixedChoice) -> f64| f.iter().map(g).collect::<Vec<_>>();
        d.set_item("fixed_formation", col_i(|c| c.formation).into_pyarray(py))?;
        d.set_item("fixed_wind_speed", col_f(|c| c.wind_mps).into_pyarray(py))?;
        d.set_item("fixed_wind_dir", col_i(|c| c.wind_dir).into_pyarray(py))?;
        d.set_item("fixed_length_m", col_f(|c| c.length_m).into_pyarray(py))?;
    }
    Ok(d)
}
