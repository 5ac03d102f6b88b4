"""The crushes a workflow config asks for, and what each is expected to cost.

One plan for everyone who needs it: the Snakefile makes its tessellations and crushes from
:class:`Plan` when it parses (``workflow/rules/common.smk``), and ``benchmarks/bench_crush.py``
prices the same crushes (:meth:`Plan.crushes`) with :class:`CostModel`, the one cost model,
which also gives the workflow's scheduling priorities (:data:`PRIORITY_COST`).

Planning runs no simulation, so it must not need the numerical engine: a broken kernel or a
missing Numba must not stop ``snakemake -n``. The two facts it needs, the defaults of
:class:`~bcm.params.CrushParams` and the cell count of a disk of given cell size
(:func:`bcm.disk.disk_size`, the polygon's area), live in modules that import no kernel.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np

from .disk import disk_size  # noqa: F401 (bcm.plan.disk_size, for the workflow)
from .params import CrushParams

FIGURES = ["fig1", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9"]
# The figures whose tables report the limit-analysis bound next to sigma_p; the LP is its own
# job, requested only by these figures' aggregates, never by a crush.
LIMIT_FIGURES = ("fig5", "fig6")
READING_FACTORS = ("bond_law", "pole", "platen_friction", "regime")
# The figures that may adopt a speed lever (their config block's ``lever``), and the fields a
# lever may set: the numerics of a crush, never the model (material, loading mode, disk).
LEVER_FIGURES = ("fig6", "fig7", "fig9")
LEVER_FIELDS = ("tol", "norm", "relax", "order", "accel", "max_sweeps", "check_every", "load_step",
                "post_peak_sweeps", "post_peak_drop", "post_peak_start")


def crush_defaults():
    """Every :class:`~bcm.params.CrushParams` field with its default, in field order."""
    return dict(vars(CrushParams()))


def load_config(*paths):
    """A workflow config from its files, each later one merged into the earlier ones as
    Snakemake's ``--configfile`` merges them (nested keys merge, lists and values replace)."""
    import yaml

    def merge(base, over):
        for k, v in over.items():
            base[k] = merge(dict(base[k]), v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
        return base

    config = {}
    for path in paths:
        with open(path) as fh:
            config = merge(config, yaml.safe_load(fh) or {})
    return config


def _fmt(x):
    return format(x, "g")


def _digest(obj, n=10):
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:n]


def _as_list(x):
    return x if isinstance(x, list) else [x]


class Plan:
    """Every tessellation and crush of a validated workflow config.

    ``tess``: tessellation id -> generate() arguments; ``runs``: run id "tess/cp" ->
    {"tess": id, "crush": every CrushParams field}; ``fig_runs``: figure (and "readings") ->
    [{"run": id, labels...}]; ``fig_tess``: figure -> [{"tess": id, labels...}]; ``limits``:
    limit id "tess/lim" -> {"tess": id, "sigma_c", "mu_s", "platen_friction"}; ``readings``:
    reading name -> {factor: level}.
    """

    def __init__(self, config):
        self.config = config
        self.defaults = crush_defaults()
        self.tess, self.runs, self.limits, self.readings = {}, {}, {}, {}
        self.fig_runs = {f: [] for f in FIGURES + ["readings"]}
        self.fig_tess = {f: [] for f in FIGURES}
        self.lever_sets = {}
        self._check_levers()
        self._plan_figures()
        self._plan_readings()
        for fig in LIMIT_FIGURES:
            for r in self.fig_runs[fig]:
                self.limit_id(r["run"])

    def tess_id(self, lam, seed, n_v=None, d0=None, d=None, pole=None):
        config = self.config
        d = config["d"] if d is None else d
        pole = config["pole"] if pole is None else pole
        spec = {
            "d": float(d),
            "n_v": None if n_v is None else int(n_v),
            "d0": None if d0 is None else float(d0),
            "lam": float(lam),
            "seed": int(seed),
            "boundary_sides": config.get("boundary_sides"),
            "pole": pole,
        }
        size = f"nv{n_v}" if n_v is not None else f"d0{_fmt(d0)}"
        # the config's pole keeps the plain id; another pole (the readings study) is named in it
        tid = f"d{_fmt(d)}_{size}_lam{_fmt(lam)}_s{seed}" + ("" if pole == config["pole"] else f"_{pole}")
        self.tess[tid] = spec
        return tid

    def run_id(self, tid, fig, snapshots=False, lever=None, **over):
        """The crush of tessellation ``tid`` for figure ``fig``: the CrushParams defaults, the config's
        ``crush`` block, the figure's, the ``lever`` settings (a dict, or None) and ``over`` (the
        figure's swept values), each over the last."""
        config = self.config
        swept = set(over) & set(config[fig].get("crush", {}))
        if swept:
            k = sorted(swept)[0]
            raise ValueError(
                f"config key {fig}.crush.{k}: {fig} sweeps {k} ({fig}.{k}); "
                f"remove it from {fig}.crush, where it would be ignored"
            )
        crush = dict(self.defaults)
        crush.update(config["crush"])
        crush.update(config[fig].get("crush", {}))
        crush.update(lever or {})
        crush.update(over)
        crush["snapshots"] = bool(snapshots)
        crush = {k: crush[k] for k in self.defaults}
        cp = f"mu{_fmt(crush['mu_s'])}_sc{_fmt(crush['sigma_c'])}_{_digest(crush)}"
        rid = f"{tid}/{cp}"
        self.runs[rid] = {"tess": tid, "crush": crush}
        return rid

    def limit_id(self, rid):
        """The limit-analysis job of run ``rid``: the same disk, sigma_c, mu_s and platen friction."""
        crush = self.runs[rid]["crush"]
        spec = {k: float(crush[k]) for k in ("sigma_c", "mu_s", "platen_friction")}
        tid = self.runs[rid]["tess"]
        lid = f"{tid}/mu{_fmt(spec['mu_s'])}_pf{_fmt(spec['platen_friction'])}_sc{_fmt(spec['sigma_c'])}"
        self.limits[lid] = {"tess": tid, **spec}
        return lid

    def n_v(self, tid):
        """The cell count of tessellation ``tid`` (from d and d0 by the polygon's area)."""
        spec = self.tess[tid]
        if spec["n_v"] is not None:
            return spec["n_v"]
        return disk_size(spec["d"], d0=spec["d0"], boundary_sides=spec["boundary_sides"], pole=spec["pole"])[2]

    def _plan_figures(self):
        config, runs, tess = self.config, self.fig_runs, self.fig_tess
        c = config["fig1"]
        for lam in c["lam"]:
            tess["fig1"].append({"tess": self.tess_id(lam, c["seed"], n_v=c["n_v"]), "lam": lam})
        c = config["fig4"]
        for lam in c["lam"]:
            t = self.tess_id(lam, c["seed"], n_v=c["n_v"])
            runs["fig4"].append({"run": self.run_id(t, "fig4", snapshots=True), "lam": lam})
        c = config["fig5"]
        for k in range(c["samples"]):
            t = self.tess_id(c["lam"], c["seed"] + k, n_v=c["n_v"])
            for sc in c["sigma_c"]:
                runs["fig5"].append({"run": self.run_id(t, "fig5", sigma_c=sc), "sigma_c_set": sc, "sample": k})
        c = config["fig6"]
        lever_mu = (c.get("lever") or {}).get("mu_s", [])
        for k in range(c["samples"]):
            t = self.tess_id(c["lam"], c["seed"] + k, n_v=c["n_v"])
            for mu in c["mu_s"]:
                self._figure_run("fig6", t, {"mu_s_set": mu, "sample": k}, lever=mu in lever_mu, mu_s=mu)
        c = config["fig7"]
        for lam in c["lam"]:
            for k in range(c["samples"]):
                t = self.tess_id(lam, c["seed"] + k, n_v=c["n_v"])
                self._figure_run("fig7", t, {"lam": lam, "sample": k})
        c = config["fig8"]
        t = self.tess_id(c["lam"], c["seed"], n_v=c["n_v"])
        runs["fig8"].append({"run": self.run_id(t, "fig8", snapshots=True), "lam": c["lam"]})
        c = config["fig9"]
        cd, cd0 = c["const_d"], c["const_d0"]
        combos = [("const_d", cd["d"], d0, lam) for lam in cd["lam"] for d0 in cd["d0"]]
        combos += [("const_d0", d, cd0["d0"], lam) for lam in cd0["lam"] for d in cd0["d"]]
        for series, d, d0, lam in combos:
            try:  # a d0 too large for its d fails here, before any job, not in a tessellate job
                disk_size(d, d0=d0, boundary_sides=config.get("boundary_sides"), pole=config["pole"])
            except ValueError as exc:
                raise ValueError(f"config key fig9.{series}: {exc}") from None
            for k in range(c["samples"]):
                t = self.tess_id(lam, c["seed"] + k, d0=d0, d=d)
                self._figure_run("fig9", t, {"series": series, "d": d, "d0": d0, "lam": lam, "sample": k})

    def _check_levers(self):
        """A figure's ``lever`` sets numerics only (:data:`LEVER_FIELDS`), and is validated on at
        least min(20, samples) disks per set (``validate_samples``, that by default): the contract
        of docs/accuracy.md, "Speed levers"."""
        for fig in LEVER_FIGURES:
            lev = self.config[fig].get("lever")
            if lev is None:
                continue
            bad = sorted(set(lev["crush"]) - set(LEVER_FIELDS))
            if bad:
                raise ValueError(
                    f"config key {fig}.lever.crush.{bad[0]}: a lever sets the numerics only "
                    f"({', '.join(LEVER_FIELDS)})"
                )
            samples = self.config[fig]["samples"]
            need = min(20, samples)
            if not need <= self._validate_samples(fig) <= samples:
                raise ValueError(
                    f"config key {fig}.lever.validate_samples: {lev['validate_samples']}; must be "
                    f">= min(20, {fig}.samples) = {need} and <= {fig}.samples = {samples}"
                )
            if fig == "fig6":
                missing = sorted(set(lev.get("mu_s", [])) - set(self.config["fig6"]["mu_s"]))
                if missing:
                    raise ValueError(f"config key fig6.lever.mu_s: {missing[0]:g} is not one of fig6.mu_s")

    def _validate_samples(self, fig):
        """How many disks per set the lever of ``fig`` is validated on: its ``validate_samples``,
        by default the contract's least, min(20, samples)."""
        return self.config[fig]["lever"].get("validate_samples", min(20, self.config[fig]["samples"]))

    def _figure_run(self, fig, tid, labels, lever=True, **over):
        """Plan the crush of one figure row: with the figure's lever where it has one that applies
        to this row (``lever``) and is adopted, and the row's validation pair where its sample is
        one of the lever's first ``validate_samples``."""
        lev = self.config[fig].get("lever") if lever else None
        if lev is not None and labels["sample"] < self._validate_samples(fig):
            sets = self.lever_sets.setdefault(fig, {"reference": [], "lever": []})
            sets["reference"].append({"run": self.run_id(tid, fig, **over), **labels})
            sets["lever"].append({"run": self.run_id(tid, fig, lever=lev["crush"], **over), **labels})
        adopted = lev is not None and lev["adopted"]
        rid = self.run_id(tid, fig, lever=lev["crush"] if adopted else None, **over)
        self.fig_runs[fig].append({"run": rid, **labels})

    @staticmethod
    def reading_name(r):
        return f"{r['bond_law']}|{r['pole']}|pf{_fmt(r['platen_friction'])}|{r['regime']}"

    def _reading_runs(self, r, stage, cfg, sets):
        """Plan the crushes of reading ``r`` on the sets ``sets`` of the config block ``cfg``."""
        name = self.reading_name(r)
        self.readings[name] = dict(r)
        over = dict(self.config["readings"]["regimes"][r["regime"]])
        over.update(bond_law=r["bond_law"], platen_friction=r["platen_friction"])
        for set_name in sets:
            c = cfg[set_name]
            for lam in _as_list(c["lam"]):
                for n_v in _as_list(c["n_v"]):
                    for k in range(c["samples"]):
                        t = self.tess_id(lam, c["seed"] + k, n_v=n_v, pole=r["pole"])
                        for mu in _as_list(c["mu_s"]):
                            self.fig_runs["readings"].append(
                                {
                                    "run": self.run_id(t, "readings", mu_s=mu, **over),
                                    "reading": name,
                                    "stage": stage,
                                    "set": set_name,
                                    "lam": lam,
                                    "n_v_set": n_v,
                                    "mu_s_set": mu,
                                    "sample": k,
                                    **{f"r_{f}": r[f] for f in READING_FACTORS},
                                }
                            )

    def _plan_readings(self):
        """The readings study: the screen varies one factor at a time from the base reading of each
        bond law (Fig 6's set); the headline readings are measured on Fig 6, 7 and 9's sets.
        """
        rc = self.config["readings"]
        named = [rc["base"]["regime"], *rc["levels"]["regime"]]
        named += [c["regime"] for c in rc["headline"]["readings"] if "regime" in c]
        for reg in named:
            if reg not in rc["regimes"]:
                raise ValueError(
                    f"config key readings: regime {reg!r} is not defined in readings.regimes "
                    f"(defined: {', '.join(rc['regimes'])})"
                )
        for law in rc["levels"]["bond_law"]:
            base = {**rc["base"], "bond_law": law}
            variants = [base] + [
                {**base, f: lev}
                for f in READING_FACTORS
                if f != "bond_law"
                for lev in rc["levels"][f]
                if lev != base[f]
            ]
            for r in variants:
                self._reading_runs(r, "screen", rc, ["screen"])
        for combo in rc["headline"]["readings"]:
            self._reading_runs({**rc["base"], **combo}, "headline", rc["headline"], ["fig6", "fig7", "fig9"])

    def crushes(self, figures=tuple(FIGURES)):
        """One row per crush of ``figures`` (figure, run and tess ids, n_v, lam, mu_s); a crush that
        several figures use is listed once, under the first, as the workflow runs it once."""
        rows, seen = [], set()
        for fig in figures:
            for r in self.fig_runs[fig]:
                if r["run"] in seen:
                    continue
                seen.add(r["run"])
                run = self.runs[r["run"]]
                rows.append({"figure": fig, "run": r["run"], "tess": run["tess"], "n_v": int(self.n_v(run["tess"])),
                             "lam": self.tess[run["tess"]]["lam"], "mu_s": float(run["crush"]["mu_s"])})
        return rows


class CostModel:
    """Wall time (s, one core) of one crush: a power law in n_v per seed spacing λ, the log-cost
    interpolated linearly in λ between them (clamped outside), times exp(mu_slope · max(μs − 0.4, 0)).

    ``curves``: {λ: (exponent, log prefactor)}. Cost grows with the cells and steeply with μs
    above 0.4 (Fig 6: progressive damage before the peak, runs that do not fail); random packings
    (λ = 0) take longer than regular ones at the same n_v.
    """

    def __init__(self, curves, mu_slope=0.0):
        if not curves:
            raise ValueError("a cost model needs at least one curve")
        self.curves = {float(lam): tuple(map(float, c)) for lam, c in sorted(curves.items())}
        self.mu_slope = float(mu_slope)

    @classmethod
    def fit(cls, n_v, lam, wall, mu_slope=0.0):
        """One least-squares power law (in log–log) per λ with runs of at least two sizes; None
        if there is none."""
        n_v, lam, wall = (np.asarray(x, float) for x in (n_v, lam, wall))
        curves = {}
        for value in np.unique(lam):
            at = lam == value
            if len(np.unique(n_v[at])) >= 2:
                curves[float(value)] = tuple(np.polyfit(np.log(n_v[at]), np.log(wall[at]), 1))
        return cls(curves, mu_slope) if curves else None

    def seconds(self, n_v, lam, mu_s=0.3):
        """The estimated wall time (s) of each crush; scalars or arrays of one shape."""
        n_v, lam, mu_s = np.broadcast_arrays(*(np.asarray(x, float) for x in (n_v, lam, mu_s)))
        lams = list(self.curves)
        # the log-cost on every curve (n_curves, n_crushes), then linear in λ between them
        logc = np.array([a * np.log(n_v.ravel()) + b for a, b in self.curves.values()])
        log_cost = np.array([np.interp(x, lams, logc[:, i]) for i, x in enumerate(lam.ravel())])
        out = np.exp(log_cost + self.mu_slope * np.maximum(mu_s.ravel() - 0.4, 0.0)).reshape(n_v.shape)
        return float(out) if out.ndim == 0 else out


# The workflow's scheduling priorities (Snakemake starts the ready jobs of highest priority
# first): a least-squares fit of log(wall time) over the first 208 crushes of the full
# config.yaml run (commit b0a66c0), Spearman rank correlation 0.87 with their measured times,
# wall ≈ 0.0362 s · n_v^1.30 · exp(−0.66 λ) · exp(4.29 max(μs − 0.4, 0)). Only its order matters,
# so a machine twice as fast needs no new fit.
PRIORITY_COST = CostModel({0.0: (1.302, -3.318), 1.0: (1.302, -3.318 - 0.663)}, mu_slope=4.286)
