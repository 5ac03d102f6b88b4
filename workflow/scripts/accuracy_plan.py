"""What the accuracy study runs, from its config block, without the engine (the workflow's
rules import this when they parse): disk specs and labels, the work-precision settings of a disk
and the stability cases. The study itself is :mod:`accuracy_lib`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

DISK_DEFAULTS = dict(d=0.01, lam=0.8, seed=1)
_DISK_KEYS = ("d", "n_v", "lam", "seed", "boundary_sides", "pole")


def disk_key(spec: dict) -> tuple:
    s = {**DISK_DEFAULTS, **spec}
    return tuple((k, s[k]) for k in _DISK_KEYS if s.get(k) is not None)


def disk_label(spec: dict) -> str:
    s = {**DISK_DEFAULTS, **spec}
    return f"nv{s['n_v']}_lam{s['lam']:g}_s{s['seed']}"


@dataclass
class Setting:
    knob: str  # "reference", "refinement", "default", "paper", a knob name or "joint"
    value: object
    overrides: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.knob}={self.value}"


def workprecision_settings(cfg: dict) -> list[Setting]:
    """The settings of a work–precision set from its config (the ``accuracy.workprecision`` block of config/config.yaml)."""
    out = [Setting("reference", "ref", dict(cfg["reference"])),
           Setting("refinement", "ref/2", dict(cfg["refinement"])),
           Setting("default", "default", dict(cfg.get("default", {})))]
    for name, spec in cfg.get("paper", {}).items():
        out.append(Setting("paper", name, dict(spec)))
    for knob, values in cfg.get("knobs", {}).items():
        for v in values:
            out.append(Setting(knob, v, {knob: v}))
    for i, spec in enumerate(cfg.get("joint", [])):
        out.append(Setting("joint", "+".join(f"{k}={v}" for k, v in spec.items()), dict(spec)))
    return out


def cfg_for_disk(cfg: dict, disk: dict) -> dict:
    """The work–precision settings that run on ``disk``.

    A ``large`` block (``{min_n_v, reference, refinement, paper, knobs, joint}``)
    replaces those keys for disks with n_v >= ``min_n_v``: the plain-NLGS
    reference at a quarter of the load step costs hours per crush at n_v = 1000,
    so large disks get a lean set with an accelerated reference. Keys the block
    does not give are inherited. The ``large`` key itself is always dropped, so
    the small disks' settings do not depend on it.
    """
    out = {k: v for k, v in cfg.items() if k != "large"}
    large = cfg.get("large")
    if large and int(disk.get("n_v", 0)) >= int(large["min_n_v"]):
        out.update({k: v for k, v in large.items() if k != "min_n_v"})
    return out


def stability_cases(cfg: dict) -> list[dict]:
    """Expand the stability config into a flat list of cases.

    ``cfg["cases"]``: list of {name, disk: {...}, params: {...}, pre_broken: int,
    sweep: {field: [values]}, disk_sweep: {field: [values]}}; a ``sweep`` or
    ``disk_sweep`` entry expands into one case per value (name suffixed).
    ``params`` are on top of ``cfg["base"]``. ``case_set: full`` appends
    ``cfg["full_extra"]``. ``timeout`` (s): the case's own, else ``cfg["timeout"]``.
    A params entry ``dt_ref_sigma_c`` fixes the time step to the automatic one at
    that σc (resolved when the case runs).
    """
    base = dict(cfg.get("base", {}))
    out = []
    cases = list(cfg["cases"])
    if cfg.get("case_set", "default") == "full":
        cases += list(cfg.get("full_extra", []))
    for c in cases:
        variants = [({}, {}, "")]
        if c.get("sweep"):
            (k, vals), = c["sweep"].items()
            variants = [({k: v}, {}, f"_{k}{v:g}" if isinstance(v, float) else f"_{k}{v}") for v in vals]
        elif c.get("disk_sweep"):
            (k, vals), = c["disk_sweep"].items()
            variants = [({}, {k: v}, f"_{k}{v}") for v in vals]
        for pov, dov, suf in variants:
            params = {**base, **c.get("params", {}), **pov}
            out.append(dict(name=c["name"] + suf, group=c["name"], disk={**c.get("disk", {}), **dov}, params=params,
                            pre_broken=int(c.get("pre_broken", 0)), limit=bool(c.get("limit", True)),
                            timeout=float(c.get("timeout", cfg.get("timeout", 900)))))
    return out
