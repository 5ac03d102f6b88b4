"""The accuracy study (workflow side; rules in workflow/rules/accuracy.smk). Instruments: work–precision sweeps, stability cases, checks against the limit load.

Everything here drives the public engine (:func:`bcm.brazilian.crush`,
:func:`bcm.limit.limit_load`); :class:`Probe`, the crush's observer, records
after every step what the crush summary does not hold:

* the largest overlap of a *non-bonded* contact (``-gap`` of contact
  elements whose ``bond_of < 0``, evaluated at the predicted configuration
  where contacts are detected), in units of d0;
* the kinetic energy of the cells alone (the crush's ``kinetic_energy``
  column also counts the top platen, whose energy comes from the loading
  spring, not from the work done on the disk);
* whether every position/velocity is finite.

It can also break bonds before the first step (``pre_broken``) through the engine's
own :meth:`~bcm.simulation.Simulation.break_bonds` (the two cells then meet through
detected contacts): the faithful "pre-broken bond" case.

Error measures against a reference crush of the same disk (same loading mode):

* ``rel_err_sigma_p`` / ``rel_err_sigma_p_contacts``: signed relative error
  of the peak of σ_F = F/d and of the contact-stress measure;
* ``rel_err_strain_at_peak``: relative error of the strain at the peak;
* ``curve_err``: L2 norm over strain of σ_F(ε) − σ_F,ref(ε) on the reference
  curve's strain points up to the reference peak, divided by the reference
  peak and by sqrt(number of points) (an RMS error in units of σp,ref);
* ``force_imbalance_at_peak``: |σ_top − σ_bottom| / σ_F at the peak — the
  equilibrium residual of the disk as a whole (zero in a quasi-static state),
  next to the solver's own ``last_change``/``error_estimate`` at the peak.

Curve and strain errors are only comparable between crushes with the same
strain definition (same ``loading`` and, in spring mode, the same spring):
otherwise they are NaN and ``curve_comparable`` is False.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from accuracy_plan import DISK_DEFAULTS, cfg_for_disk, disk_key, disk_label, workprecision_settings
from bcm.brazilian import CrushParams, crush
from bcm.limit import limit_load
from bcm.tessellation import generate

_TESS_CACHE: dict = {}

# ---------------------------------------------------------------- disks

def make_disk(spec: dict):
    """Tessellation of a disk spec {n_v, lam, seed, d, boundary_sides, pole} (memoised)."""
    key = disk_key(spec)
    if key not in _TESS_CACHE:
        kw = dict(key)
        d = kw.pop("d")
        _TESS_CACHE[key] = generate(d, **kw)
    return _TESS_CACHE[key]


def central_side(tess) -> int:
    """Index of the interior side whose midpoint is nearest the disk centre."""
    s = tess.sides
    mid = 0.5 * (s.p0 + s.p1)
    c = tess.boundary.mean(axis=0)
    return int(np.argmin(np.hypot(mid[:, 0] - c[0], mid[:, 1] - c[1])))


# ---------------------------------------------------------------- probe

class Probe:
    """Crush observer (:func:`bcm.brazilian.crush`'s ``observer``) recording overlap, cell kinetic
    energy and finiteness after every step. ``pre_broken``: bond indices (``tess.sides`` rows)
    broken before step 1, with :meth:`bcm.simulation.Simulation.break_bonds`."""

    def __init__(self, pre_broken=()):
        self.pre_broken = [int(b) for b in pre_broken]
        self.max_overlap = []  # m, per step
        self.ke_cells = []  # J/m, per step
        self.finite = True

    def start(self, sim):
        if self.pre_broken:
            sim.break_bonds(self.pre_broken)

    def after_step(self, sim, info):
        self.max_overlap.append(sim.max_overlap())
        self.ke_cells.append(sim.kinetic_energy(sim.polys))
        if not (np.all(np.isfinite(sim.pos)) and np.all(np.isfinite(sim.vel))):
            self.finite = False


# ---------------------------------------------------------------- one crush, measured

def make_params(base: dict | None = None, overrides: dict | None = None) -> CrushParams:
    kw = {**(base or {}), **(overrides or {})}
    return CrushParams(**kw)


def energy_measures(series: pd.DataFrame, ke_cells, stiffness: float, d: float) -> dict:
    """Energy balance: cell KE vs work of the top platen on the disk; total KE vs spring work on the platen."""
    w = series["work"].to_numpy()
    ke = np.asarray(ke_cells, dtype=float)
    n = min(len(w), len(ke))
    w, ke = w[:n], ke[:n]
    wmax = float(np.max(np.abs(w), initial=0.0))
    # KE of the cells against the work input so far (clipped at 0: in long runs at high load the
    # rigid disk's height drifts by ~1e-7 d, which times a huge platen force makes W noisy, even < 0)
    excess = ke - np.maximum(w, 0.0)
    out = dict(
        max_work=wmax,
        min_work_rel=float(np.min(w, initial=0.0) / wmax) if wmax > 0 else 0.0,
        max_ke_cells=float(np.max(ke, initial=0.0)),
        energy_excess_cells=float(np.max(excess, initial=0.0)),
        energy_excess_cells_rel=float(np.max(excess, initial=0.0) / wmax) if wmax > 0 else 0.0,
    )
    # whole system (cells + top platen): the spring's work on the platen, ∫ F_spring dy_platen
    fs = series["sigma_spring"].to_numpy() * d
    if np.all(np.isfinite(fs)) and stiffness > 0:
        dy = np.diff(np.concatenate([[0.0], series["strain_platen"].to_numpy() * d]))
        ws = np.cumsum(fs * dy)
        ket = series["kinetic_energy"].to_numpy()
        wsm = float(np.max(np.abs(ws), initial=0.0))
        ex = float(np.max(ket - ws, initial=0.0))
        out.update(max_work_spring=wsm, energy_excess_total=ex, energy_excess_total_rel=ex / wsm if wsm > 0 else 0.0)
    else:
        out.update(max_work_spring=float("nan"), energy_excess_total=float("nan"), energy_excess_total_rel=float("nan"))
    return out


def measure_crush(tess, params: CrushParams, *, repeats: int = 1, pre_broken=(), lp=None) -> tuple[dict, pd.DataFrame]:
    """Run ``crush`` ``repeats`` times (deterministic: repeats only time it); return (row, series).

    The row holds the summary's scalars plus the probe's measurements, the
    median wall time over repeats and, when ``lp`` (a LimitResult) is given,
    ``sigma_p_over_lp``.
    """
    walls = []
    res = None
    probe = None
    for _ in range(max(1, int(repeats))):
        probe = Probe(pre_broken)
        res = crush(tess, params, observer=probe)
        walls.append(res.summary["wall_time"])
    s = res.summary
    ser = res.series
    d0 = float(tess.params["d0"])
    d = float(tess.params["d"])
    row = {k: v for k, v in s.items() if isinstance(v, (int, float, str, bool, np.integer, np.floating)) or v is None}
    row.update(wall_time=float(np.median(walls)), wall_time_min=float(np.min(walls)), repeats=len(walls))
    pk = ser.loc[ser.step == s["peak_step"]]
    if len(pk):
        pk = pk.iloc[0]
        row.update(
            last_change_at_peak=float(pk.last_change),
            force_imbalance_at_peak=float(abs(pk.sigma_top - pk.sigma_bottom) / pk.sigma_F) if pk.sigma_F > 0 else float("nan"),
        )
    else:
        row.update(last_change_at_peak=float("nan"), force_imbalance_at_peak=float("nan"))
    pre = ser[(ser.step <= s["peak_step"]) & (ser.sigma_F > 0.05 * max(s["sigma_p"], 0.0))]
    row["max_force_imbalance_to_peak"] = float(np.max(np.abs(pre.sigma_top - pre.sigma_bottom) / pre.sigma_F)) if len(pre) else float("nan")
    row["max_overlap_over_d0"] = float(max(probe.max_overlap, default=0.0) / d0)
    row["finite_state"] = bool(probe.finite)
    num = ser.drop(columns=[c for c in ser.columns if ser[c].dtype == object])
    row["finite_series"] = bool(np.all(np.isfinite(num.drop(columns=["sigma_spring"] if params.loading == "velocity" else []).to_numpy(dtype=float))))
    row.update(energy_measures(ser, probe.ke_cells, s["derived"]["stiffness"], d))
    row["min_side_over_d0"] = float(tess.params.get("min_side_over_d0", float("nan")))
    row["n_sides"] = int(len(tess.sides))
    row["dt_over_tstar"] = float(s["derived"]["dt"] / (d0 * math.sqrt(params.density / params.sigma_c)))
    if lp is not None:
        row["lp_status"] = lp.status
        row["sigma_lp_over_sigma_c"] = float(lp.sigma_over_sigma_c)
        # a (numerically) zero LP capacity is a mechanism: no ratio, flagged instead
        row["lp_zero_capacity"] = bool(lp.status == "bounded" and lp.sigma_over_sigma_c <= 1e-9)
        row["sigma_p_over_lp"] = (float(s["sigma_p_over_sigma_c"] / lp.sigma_over_sigma_c)
                                  if lp.status == "bounded" and not row["lp_zero_capacity"] else float("nan"))
    for k in ("tol", "norm", "loading", "load_step", "strain_step", "spring_period", "max_sweeps", "platen_mass_ratio",
              "sigma_c", "mu_s", "platen_friction", "density", "break_velocity_factor", "relax", "dt_factor"):
        row[f"p_{k}"] = getattr(params, k)
    return row, ser


def curve_error(series: pd.DataFrame, ref: pd.DataFrame, ref_peak_step: int, sigma_ref: float) -> float:
    """RMS of σ_F(ε) − σ_F,ref(ε) over the reference curve's points up to its peak, over σp,ref."""
    r = ref[ref.step <= ref_peak_step]
    if len(r) < 2 or not (sigma_ref > 0):
        return float("nan")
    x = series.strain.to_numpy()
    y = series.sigma_F.to_numpy()
    o = np.argsort(x, kind="stable")
    xi = r.strain.to_numpy()
    yi = np.interp(xi, x[o], y[o], right=y[o][-1])
    return float(np.sqrt(np.mean((yi - r.sigma_F.to_numpy()) ** 2)) / sigma_ref)


def errors_vs_reference(row: dict, series: pd.DataFrame, ref_row: dict, ref_series: pd.DataFrame) -> dict:
    def rel(a, b):
        return float(a / b - 1.0) if (b and math.isfinite(b) and math.isfinite(a)) else float("nan")

    comparable = row["p_loading"] == ref_row["p_loading"] and (
        row["p_loading"] != "spring" or row["p_spring_period"] == ref_row["p_spring_period"])
    out = dict(
        rel_err_sigma_p=rel(row["sigma_p"], ref_row["sigma_p"]),
        rel_err_sigma_p_contacts=rel(row["sigma_p_contacts"], ref_row["sigma_p_contacts"]),
        curve_comparable=bool(comparable),
        rel_err_strain_at_peak=rel(row["strain_at_peak"], ref_row["strain_at_peak"]) if comparable else float("nan"),
        curve_err=curve_error(series, ref_series, ref_row["peak_step"], ref_row["sigma_p"]) if comparable else float("nan"),
    )
    out["abs_err_sigma_p"] = abs(out["rel_err_sigma_p"])
    return out


# ---------------------------------------------------------------- work–precision

def run_workprecision_disk(disk: dict, cfg: dict, *, log=print) -> tuple[pd.DataFrame, pd.DataFrame]:
    """All settings of ``cfg`` on one disk. Returns (table, curves).

    ``cfg``: base (CrushParams fields common to all), reference, refinement,
    default, paper {name: overrides}, knobs {field: [values]}, joint [overrides],
    repeats. Errors are relative to the reference (same loading mode); paper
    settings in velocity mode are also compared with the spring reference for σp.
    """
    cfg = cfg_for_disk(cfg, disk)  # idempotent: the workflow passes it already resolved
    tess = make_disk(disk)
    base = dict(cfg.get("base", {}))
    lp = limit_load(tess, base.get("sigma_c", 1e7), base.get("mu_s", 0.3), base.get("platen_friction", 0.3))
    rows, curves = [], []
    ref = None
    ref_by_mode = {}
    for st in workprecision_settings(cfg):
        params = make_params(base, st.overrides)
        t0 = time.perf_counter()
        try:
            row, ser = measure_crush(tess, params, repeats=cfg.get("repeats", 1), lp=lp)
            row["error"] = ""
        except Exception as exc:  # a setting that fails is a data point, not a crash
            row, ser = dict(status="error", error=f"{type(exc).__name__}: {exc}"), None
        row.update(disk=disk_label(disk), n_v=disk.get("n_v"), lam=disk.get("lam", DISK_DEFAULTS["lam"]),
                   seed=disk.get("seed", DISK_DEFAULTS["seed"]), knob=st.knob, value=str(st.value),
                   overrides=repr(st.overrides))
        if st.knob == "reference":
            ref = (row, ser)
            ref_by_mode[params.loading] = ref
        if ser is not None and ref is not None:
            mode_ref = ref_by_mode.get(params.loading, ref)
            row.update(errors_vs_reference(row, ser, *mode_ref))
            if mode_ref is not ref:  # σp against the spring reference too
                row["rel_err_sigma_p_vs_spring_ref"] = row["sigma_p"] / ref[0]["sigma_p"] - 1.0
            else:
                row["rel_err_sigma_p_vs_spring_ref"] = row.get("rel_err_sigma_p", float("nan"))
            c = ser[["step", "strain", "sigma_F", "sigma_contacts"]].copy()
            c["disk"], c["knob"], c["value"] = row["disk"], st.knob, str(st.value)
            curves.append(c)
        log(f"[workprecision] {row['disk']} {st.label}: status={row.get('status')} "
            f"sigma_p/sigma_c={row.get('sigma_p_over_sigma_c', float('nan')):.4f} "
            f"err={row.get('rel_err_sigma_p', float('nan')):+.2e} wall={time.perf_counter() - t0:.1f}s")
        rows.append(row)
    table = pd.DataFrame(rows)
    return table, (pd.concat(curves, ignore_index=True) if curves else pd.DataFrame())


def scatter_of(table: pd.DataFrame, knob: str = "reference") -> float:
    """Sample-to-sample coefficient of variation of σp/σc over the disks of a (n_v, lam) group at one setting."""
    r = table[table.knob == knob]
    if len(r) < 2:
        return float("nan")
    x = r.sigma_p_over_sigma_c.to_numpy(dtype=float)
    return float(np.std(x, ddof=1) / np.mean(x))


def choose_default(table: pd.DataFrame, knob: str, scatter: float, fraction: float = 0.2):
    """The cheapest value of ``knob`` whose worst |σp error| over the disks is below ``fraction``·scatter."""
    r = table[(table.knob == knob) & table.abs_err_sigma_p.notna()]
    if not len(r) or not math.isfinite(scatter):
        return None
    g = r.groupby("value").agg(err=("abs_err_sigma_p", "max"), wall=("wall_time", "median"))
    ok = g[g.err < fraction * scatter]
    return None if not len(ok) else ok.wall.idxmin()


# ---------------------------------------------------------------- stability

def run_stability_case(case: dict, *, energy_tol: float = 1e-2, overlap_tol: float = 0.05, lp_tol: float = 0.01) -> dict:
    """One stability case → a row; never raises (an error becomes status "error" with its message)."""
    t0 = time.perf_counter()
    row = dict(case=case["name"], group=case["group"], disk=disk_label(case["disk"]), n_v=case["disk"].get("n_v"),
               lam=case["disk"].get("lam", DISK_DEFAULTS["lam"]), seed=case["disk"].get("seed", DISK_DEFAULTS["seed"]),
               overrides=repr(case["params"]), pre_broken=case.get("pre_broken", 0), error="")
    try:
        tess = make_disk(case["disk"])
    except Exception as exc:
        row.update(status="error", error=f"tessellation: {type(exc).__name__}: {exc}", wall_time=time.perf_counter() - t0)
        row.update(stability_checks(row, energy_tol=energy_tol, overlap_tol=overlap_tol, lp_tol=lp_tol))
        return row
    try:
        kw = dict(case["params"])
        if "dt_ref_sigma_c" in kw:  # fixed physical time step: the default one at this σc
            ref_sc = kw.pop("dt_ref_sigma_c")
            rho = kw.get("density", CrushParams.density)
            kw["dt"] = kw.get("dt_factor", CrushParams.dt_factor) * float(tess.params["d0"]) * math.sqrt(rho / ref_sc)
        params = make_params({}, kw)
        params.validate()
        pb = [central_side(tess)] if case.get("pre_broken") else []
        lp = None
        if case.get("limit", True):
            intact = None
            if pb:
                intact = np.ones(len(tess.sides), dtype=bool)
                intact[pb] = False
            lp = limit_load(tess, params.sigma_c, params.mu_s, params.platen_friction, intact=intact)
        r, _ = measure_crush(tess, params, pre_broken=pb, lp=lp)
        row.update(r)
        row["case"], row["group"] = case["name"], case["group"]
    except Exception as exc:
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
    row["total_wall_time"] = time.perf_counter() - t0
    row.update(stability_checks(row, energy_tol=energy_tol, overlap_tol=overlap_tol, lp_tol=lp_tol))
    return row


def stability_checks(row: dict, *, energy_tol: float = 1e-2, overlap_tol: float = 0.05, lp_tol: float = 0.01) -> dict:
    """Pass/fail of one stability row: finite (or a clear error), energy, overlap, σp ≤ σ_LP(1+tol)."""
    err = row.get("status") == "error"
    finite = err or (bool(row.get("finite_state")) and bool(row.get("finite_series"))
                     and math.isfinite(row.get("sigma_p", float("nan"))))
    energy = err or row.get("energy_excess_cells_rel", 0.0) <= energy_tol
    overlap = err or row.get("max_overlap_over_d0", 0.0) <= overlap_tol
    # σp ≤ σ_LP (1 + lp_tol) + 3 load increments: a side at its threshold holds its force until it
    # opens faster than break_velocity, which takes a few steps while the driver keeps loading
    # (measured: 1.7 increments at the default load step, 2.6 at 10x). Velocity loading is not
    # quasi-static (the platen speed is imposed on rigid cells): no LP check there.
    r = row.get("sigma_p_over_lp", float("nan"))
    spring = row.get("p_loading", "spring") == "spring"
    lp_ok = True
    if not err and spring and isinstance(r, float) and math.isfinite(r):
        allow = 3.0 * row.get("p_load_step", 0.0) / row.get("sigma_lp_over_sigma_c", float("inf"))
        lp_ok = r <= 1 + lp_tol + allow
    return dict(ok_finite=bool(finite), ok_energy=bool(energy), ok_overlap=bool(overlap), ok_lp=bool(lp_ok),
                ok=bool(finite and energy and overlap and lp_ok), clear_error=bool(err and row.get("error")))
