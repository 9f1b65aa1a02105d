"""The sweep specification (a TOML file, format in ``docs/sweeps.md``) and its grid of points.

    [sweep]                       # scenario: a shipped scenario by name, or a path (relative to the spec)
    scenario = "default"
    [simulation]                  # optional: overrides the template's [simulation] keys
    duration_s = 0.2
    [grid]                        # axes; the points are their Cartesian product, in the order given
    crack_percent = [0, 30, 60]   # a Case knob (cemg.study.case.Case): crack_percent, crack_start, load,
    load = ["25lb", "50lb"]       #   gear_torque_Nm, V_ll_V, f_s_Hz, speed_Hz, friction_mu, template, faults
    "electrical.V_ll" = [380.0, 400.0]   # or any FMU parameter by qualified name alias.parameter
                                  # or several grids, [[grid]] tables: their points joined in order, a
                                  # point two grids share run once; an axis a grid leaves out is the template's
    [noise]
    snr_db = [-10, 10]            # dB; "inf" (a string) or inf: the noise-free baseline (one seed); or a table
                                  #   by channel name: { vibration = [-10, 0, "inf"], current = [0, 60, "inf"] }
    seeds = 2                     # a count (0 .. n-1) or a list of distinct integers
    presets = { current = ["LA55P_NI9234"] }   # measurement chains (cemg.analysis.sensors.PRESET_CHAINS) by
                                  #   channel, each a methods task per point x seed (with methods = true)
    [analysis]
    channels = ["mechanical.y_p", "electrical.i_as"]   # logged variables, or a table name = variable
    angle_channel = "mechanical.theta_p"   # the averaging shaft's angle, rad (default: the scenario's [channels] angle)
    vmd_K = 5
    snr_reference = "as_given"    # or "fluctuating": what the SNR is relative to (cemg.analysis.noise)
    methods = true                # also the methods beside LE/CD per record (cemg.analysis.pipeline.analyse_methods)
    chain = true                  # false: no VMD -> LE/CD chain (a methods-only sweep such as the map)
    record_lengths_s = [4, 8]     # methods on the first T s of each run too (default: the whole run)
    vmd_max_iter = 2000           # the VMD's iteration cap (at most vmd_max_iter - 1 sweeps; default 500)
    require_vmd_convergence = true   # the reports leave unconverged decompositions out and count them
    [dataset]                     # optional: labelled signal windows (one pinion revolution per row)
    enabled = true
    split_by = "point"            # the split's unit: one simulated run (default), or a grid axis ("load")
    test_values = ["50lb"]        # with a grid axis: the values held out (default: drawn by split_seed)
    [output]
    dir = "sweep_output"          # relative to the working directory; cache = <dir> unless given

Every mistake is reported once by :class:`SweepSpecError`, naming the file, the key and what is allowed.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from cemg.errors import CemgError

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

SWEEP_DIR = Path(__file__).resolve().parent / "sweeps"
CASE_AXES = ("crack_percent", "crack_start", "crack_angle_deg", "crack_path", "load", "gear_torque_Nm", "V_ll_V",
             "f_s_Hz",
             # the transmission-error faults (cemg.study.case.FAULT_FIELDS; tests/study/test_case.py checks the two agree)
             "spall_depth_um", "spall_length_mm", "spall_position_mm", "missing_tooth", "broken_tooth",
             "pinion_runout_um", "gear_runout_um", "pitch_error_um",
             # the operating condition (the supply's scenario, the commanded speed, the teeth's friction)
             "template", "speed_Hz", "friction_mu")
TOP_KEYS = {"sweep", "simulation", "grid", "noise", "analysis", "dataset", "output", "report"}
NOISE_KEYS = {"snr_db", "seeds", "presets"}
#: the ``measurement`` column of the rows of the SNR axis (white noise, :func:`cemg.analysis.noise.awgn`);
#: a preset's rows carry the preset's name
AWGN = "awgn"
#: what the channel of each role must carry for a measurement preset (cemg.analysis.sensors.PresetChain.quantity)
#: and where a preset reads it: a current sensor the current channel's own variable; an accelerometer the
#: acceleration of the vibration channel's FMU, ``<alias>.<ACCELERATION_VARIABLE>`` (the gear pair logs its
#: pinion's y acceleration as ``a_yp``, m/s^2), whatever the channel's own variable (a displacement ``y_p``)
PRESET_QUANTITY = {"current": "current", "vibration": "acceleration"}
ACCELERATION_VARIABLE = "a_yp"
ANALYSIS_KEYS = {"channels", "vmd_K", "vmd_options", "vmd_max_iter", "require_vmd_convergence", "points_per_rev",
                 "angle_channel", "mesh_order", "snr_reference", "methods", "chain", "record_lengths_s"}
DATASET_KEYS = {"enabled", "points_per_rev", "test_fraction", "split_seed", "max_revolutions", "split_by",
                "test_values"}
#: the data set's split unit: one simulated run (grid point), or one value of a grid axis (``split_by = "load"``)
SPLIT_POINT = "point"
#: the VMD's iteration cap may be raised up to this (each sweep costs about a VMD's run time / n_iter)
VMD_MAX_ITER_LIMIT = 100_000
#: VMD modes allowed (analysis.vmd_K, cemg study --K)
VMD_K_RANGE = (1, 20)
#: SNRs allowed, dB (besides +inf, the noise-free baseline): -100 dB is noise 1e10 times the signal's power,
#: +200 dB noise 1e-20 times it, below float64's resolution of the signal (about 1e-16 in amplitude,
#: -320 dB in power, so nothing beyond +200 dB differs from the baseline but the cost)
SNR_RANGE_DB = (-100.0, 200.0)
#: TSA (and data-set) points per revolution allowed: 8 .. 65,536 (2**16). The reference run has about
#: 100 kHz / 25 Hz = 4,000 samples per pinion revolution; more points than samples only interpolates, and
#: 1e8 points would be 0.8 GB per averaged revolution and mode
POINTS_PER_REV_RANGE = (8, 65_536)
#: the largest grid run without --max-points: 10,000 grid points (simulations) and 10 analyses per point
#: allowed, 100,000 analyses (point x channel x SNR x seed); beyond it a sweep is refused before planning
MAX_POINTS = 10_000
ANALYSES_PER_POINT = 10


class SweepSpecError(CemgError, ValueError):
    """A sweep spec with a missing, unknown or out-of-range key; the message names the file and the key."""


@dataclass
class SweepSpec:
    source: str                      # the spec file (or "<string>")
    scenario: str                    # the template: shipped name or path
    grid: dict                       # axis -> list of values (insertion order = point order); with several
                                     # grids, every axis of any of them with the values of all, in order
    snrs_db: tuple = (-10.0, 10.0)  # every channel's SNR axis, dB (the union where channel_snrs_db is given)
    seeds: tuple = (0,)
    channel_snrs_db: dict | None = None   # channel name -> its own SNR axis (dB); None: snrs_db for every channel
    presets: dict = field(default_factory=dict)   # channel name -> measurement preset names (PRESET_CHAINS)
    channels: dict = field(default_factory=dict)   # name -> logged variable
    K: int = 5
    vmd_options: dict | None = None  # overrides of cemg.analysis.pipeline.VMD_DEFAULTS (max_iter included)
    require_vmd_convergence: bool = False   # True: the reports leave unconverged decompositions out (counted)
    points_per_rev: int = 4000       # TSA points per pinion revolution
    angle_channel: str | None = None   # the shaft angle the records are averaged over (rad); parse_spec
                                       # fills it from the scenario's [channels] angle
    mesh_order: int | None = None    # None: the run's own Z_p
    snr_reference: str = "as_given"  # what the SNR is relative to (cemg.analysis.noise.REFERENCES)
    methods: bool = False            # also one row of diagnosis methods per (point, channel, SNR, seed)
    chain: bool = True               # the VMD -> TSA -> LE/CD chain per (point, channel, SNR, seed)
    record_lengths_s: list | None = None   # methods on the first T s of each run; None: the whole run
    simulation: dict = field(default_factory=dict)
    dataset: dict | None = None      # None: no data set; else the [dataset] settings with defaults
    output_dir: Path | None = None
    transfer: bool = False           # [report] transfer: the map's report computes the linearised paths
    grids: tuple = ()                # the sub-grids ([[grid]] tables), each axis -> values; () = (grid,)
    grid_settings: tuple = ()        # per sub-grid, its own GRID_SETTINGS (duration_s, record_lengths_s, snr_db)

    def __post_init__(self):
        if not self.grids:
            self.grids = (self.grid,)
        if not self.grid_settings:
            self.grid_settings = tuple({} for _ in self.grids)

    def points(self):
        """The grid points, one at a time (a generator): one dict axis -> value per point (each grid's
        Cartesian product, the last axis fastest, the grids in order; a point already given by an earlier
        grid with the same settings is not given again)."""
        return (values for values, _ in self.points_with_settings())

    def points_with_settings(self):
        """``(values, settings)`` per point: :meth:`points` with its grid's own settings (a dict of
        :data:`GRID_SETTINGS`, empty where the grid overrides nothing)."""
        def gen():
            seen = set()
            for grid, settings in zip(self.grids, self.grid_settings):
                axes = list(grid)
                for values in itertools.product(*(grid[a] for a in axes)):
                    point = dict(zip(axes, values))
                    if len(self.grids) > 1:
                        key = repr((sorted(point.items()), sorted(settings.items())))
                        if key in seen:
                            continue
                        seen.add(key)
                    yield point, settings
        return gen()

    def snrs_of(self, settings: dict) -> tuple:
        """The SNRs (dB) of a point of a grid with these settings: the grid's own, else ``[noise] snr_db``."""
        return settings.get("snr_db", self.snrs_db)

    def record_lengths_of(self, settings: dict) -> list | None:
        """The record lengths (s) of a point of a grid with these settings: the grid's own, else [analysis]'s."""
        return settings.get("record_lengths_s", self.record_lengths_s)

    @property
    def n_points(self) -> int:
        """The number of grid points (simulations): the product of the axes' lengths, summed over the grids
        (an upper bound where grids share points, each run once)."""
        return sum(math.prod(len(v) for v in grid.values()) for grid in self.grids)

    def snrs_for(self, channel: str, settings: dict | None = None) -> tuple:
        """The SNR axis (dB, +inf: the noise-free baseline) of one channel (by its name in ``channels``); with
        ``settings``, of the points of the grid that has them (its own ``snr_db``, else the spec's)."""
        if settings and "snr_db" in settings:
            by_channel = settings.get("channel_snrs_db")
            return tuple(by_channel[channel] if by_channel else settings["snr_db"])
        if self.channel_snrs_db is None:
            return tuple(self.snrs_db)
        return tuple(self.channel_snrs_db[channel])

    def presets_for(self, channel: str, settings: dict | None = None) -> tuple:
        """The measurement presets (names of :data:`cemg.analysis.sensors.PRESET_CHAINS`) of one channel; with
        ``settings``, of the points of the grid that has them (its own ``presets``, else the spec's)."""
        presets = settings["presets"] if settings and "presets" in settings else self.presets
        return tuple(presets.get(channel, ()))

    @property
    def n_analyses(self) -> int:
        """The analyses of the grid: points x per channel (seeds per SNR, the noise-free baseline has one;
        plus seeds per measurement preset)."""
        per_point = sum(sum(len(self.seeds) if math.isfinite(s) else 1 for s in self.snrs_for(c))
                        + len(self.seeds) * len(self.presets_for(c)) for c in self.channels)
        return self.n_points * per_point

    @property
    def case_axes(self) -> list[str]:
        return [a for a in self.grid if a in CASE_AXES]

    @property
    def parameter_axes(self) -> list[str]:
        return [a for a in self.grid if a not in CASE_AXES]

    def analysis_settings(self) -> dict:
        """What an analysis depends on besides its signal (part of its cache key)."""
        return {"K": self.K, "vmd_options": self.vmd_options, **self.methods_settings()}

    def methods_settings(self) -> dict:
        """What a methods row depends on besides its signal (part of its cache key; no VMD setting)."""
        return {"points_per_rev": self.points_per_rev, "angle_channel": self.angle_channel,
                "mesh_order": self.mesh_order, "snr_reference": self.snr_reference}


def shipped_sweep(name_or_path: str | Path) -> Path:
    """A shipped sweep spec by name (``"reference"``) or a path."""
    from cemg.study.case import shipped_file

    return shipped_file(SWEEP_DIR, name_or_path, "sweep", SweepSpecError)


def load_spec(path: str | Path) -> SweepSpec:
    path = shipped_sweep(path)
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError(f"{path}: not valid TOML ({exc})") from None
    return parse_spec(doc, source=str(path), base_dir=path.parent)


def _snr(v, err):
    if isinstance(v, str) and v.strip().lower() in ("inf", "+inf"):
        return math.inf
    lo, hi = SNR_RANGE_DB
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (lo <= v <= hi or v == math.inf):
        raise err("noise.snr_db", f"value {v!r} must be a number of dB in [{lo:g}, {hi:g}], or \"inf\" for the "
                                  "noise-free baseline")
    return float(v)


def _vmd_K(K, err):
    lo, hi = VMD_K_RANGE
    if isinstance(K, bool) or not isinstance(K, int) or not lo <= K <= hi:
        raise err("analysis.vmd_K", f"= {K!r} must be an integer in {lo}..{hi}")
    return K


def _points_per_rev(ppr, err, key):
    lo, hi = POINTS_PER_REV_RANGE
    if isinstance(ppr, bool) or not isinstance(ppr, int) or not lo <= ppr <= hi:
        raise err(key, f"= {ppr!r} must be an integer in {lo}..{hi:,} (points per revolution)")
    return ppr


def _record_lengths(lengths, methods, err):
    if lengths is None:
        return None
    if not methods or not isinstance(lengths, (list, tuple)) or not lengths or any(
            isinstance(T, bool) or not isinstance(T, (int, float)) or not 0 < T < math.inf for T in lengths) \
            or len(set(lengths)) != len(lengths):
        raise err("analysis.record_lengths_s", f"= {lengths!r} must be a list of distinct positive record "
                                               "lengths in s (with methods = true)")
    return sorted(float(T) for T in lengths)


def check_spec(spec: "SweepSpec") -> None:
    """The settings of a spec object checked as :func:`parse_spec` checks them in a file, for a spec made or
    changed in code (``cemg study`` puts its flags into the shipped spec with ``dataclasses.replace``)."""
    def err(key, msg):
        return SweepSpecError(f"{spec.source}: {key} {msg}")

    _vmd_K(spec.K, err)
    _points_per_rev(spec.points_per_rev, err, "analysis.points_per_rev")
    if spec.dataset is not None:
        _points_per_rev(spec.dataset["points_per_rev"], err, "dataset.points_per_rev")
    _check_snr_axes(spec, err)
    _presets_of({c: list(v) for c, v in spec.presets.items()} or None,
                {"channels": spec.channels, "methods": spec.methods}, err)
    vmd_options_of({"vmd_options": spec.vmd_options} if spec.vmd_options is not None else {}, err)
    _record_lengths(spec.record_lengths_s, spec.methods, err)


def check_size(spec: "SweepSpec", max_points: int | None = None) -> None:
    """Refuse a grid beyond ``max_points`` grid points (default :data:`MAX_POINTS`) or ``ANALYSES_PER_POINT``
    analyses per allowed point, counted from the axes' lengths before anything is planned."""
    limit = MAX_POINTS if max_points is None else max_points
    n, m = spec.n_points, spec.n_analyses
    if n > limit or m > ANALYSES_PER_POINT * limit:
        axes = "; ".join(f"{c}: {len(spec.snrs_for(c))} SNR(s) ({sum(math.isfinite(s) for s in spec.snrs_for(c))} "
                         f"noisy), {len(spec.presets_for(c))} preset(s)" for c in spec.channels)
        raise SweepSpecError(
            f"{spec.source}: the grid has {n:,} point(s) x {len(spec.channels)} channel(s) ({axes}; "
            f"{len(spec.seeds):,} seed(s) each noisy SNR and preset) = {m:,} analyses, beyond the limit of "
            f"{limit:,} points and {ANALYSES_PER_POINT * limit:,} analyses; cemg sweep --max-points N "
            f"(run_sweep(max_points=N)) allows N points and {ANALYSES_PER_POINT} N analyses")


def check_map_grid(spec: "SweepSpec") -> None:
    """A methods-only sweep (``chain = false``) writes the detectability map
    (:func:`cemg.study.detectability.detectability_map`): healthy records against cracked ones, so its grid
    needs a ``crack_percent`` axis with 0 % and at least one cracked level."""
    if spec.chain:
        return
    if len(spec.grids) > 1 or any(a in spec.grid for a in FAULT_AXES if a != "crack_percent"):
        _check_fault_grid(spec)
        return
    levels = spec.grid.get("crack_percent")
    if levels is None:
        raise SweepSpecError(f"{spec.source}: grid has no crack_percent axis; a methods-only sweep "
                             "(analysis.chain = false) writes the detectability map, which needs crack levels: "
                             "0 (healthy) and at least one cracked level")
    if 0 not in levels or len(levels) < 2:
        raise SweepSpecError(f"{spec.source}: grid.crack_percent = {levels} must hold 0 (the healthy reference) "
                             "and at least one cracked level: a methods-only sweep (analysis.chain = false) "
                             "writes the detectability map of healthy against cracked records")


#: the grid axes that make a point faulty (a crack level, or a fault of docs/faults.md)
FAULT_AXES = ("crack_percent", "spall_depth_um", "missing_tooth", "broken_tooth", "pinion_runout_um",
              "gear_runout_um", "pitch_error_um")


def _check_fault_grid(spec: "SweepSpec") -> None:
    """A methods-only sweep over several grids or fault types (the map over faults,
    :mod:`cemg.study.fault_map`) compares healthy points with faulty ones: some point must be healthy (every
    fault axis it sets at zero) and some faulty."""
    healthy = faulty = False
    for point in spec.points():
        if any(point.get(a) for a in FAULT_AXES):
            faulty = True
        else:
            healthy = True
        if healthy and faulty:
            return
    raise SweepSpecError(f"{spec.source}: the grid has no {'healthy' if faulty else 'faulty'} point: a methods-only "
                         "sweep (analysis.chain = false) writes the detectability map of healthy against faulty "
                         f"records, so some point needs every fault axis ({', '.join(FAULT_AXES)}) at 0 and some "
                         "point a fault")


def vmd_options_of(ana: dict, err) -> dict | None:
    """``vmd_options`` of an [analysis] table checked against the chain's VMD settings, with
    ``vmd_max_iter`` put in (``err(key, message)`` makes the error)."""
    from cemg.analysis.pipeline import VMD_DEFAULTS

    options = ana.get("vmd_options")
    if options is not None:
        allowed = sorted({*VMD_DEFAULTS, "penalty_factor"})
        if not isinstance(options, dict) or set(options) - set(allowed):
            raise err("analysis.vmd_options", f"= {options!r} must be a table of VMD settings; allowed keys {allowed}")
        options = dict(options)
    for key, value in (("analysis.vmd_max_iter", ana.get("vmd_max_iter")),
                       ("analysis.vmd_options.max_iter", (options or {}).get("max_iter"))):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or not 2 <= value <= VMD_MAX_ITER_LIMIT):
            raise err(key, f"= {value!r} must be an integer in 2..{VMD_MAX_ITER_LIMIT} (the VMD makes at most "
                           "max_iter - 1 sweeps)")
    if "vmd_max_iter" in ana:
        if options and "max_iter" in options:
            raise err("analysis.vmd_max_iter", "and analysis.vmd_options.max_iter are both given; give one")
        options = {**(options or {}), "max_iter": ana["vmd_max_iter"]}
    return options


def _split(ds: dict, grid: dict, err) -> dict:
    """The data set's split settings: ``split_by`` (``"point"`` or a grid axis) and ``test_values``."""
    by = ds.get("split_by", SPLIT_POINT)
    axes = list(grid)
    if by != SPLIT_POINT and by not in axes:
        raise err("dataset.split_by", f"= {by!r}; allowed {SPLIT_POINT!r} (one simulated run per group) or a grid "
                                      f"axis {axes}")
    values = ds.get("test_values")
    if values is not None:
        if by == SPLIT_POINT:
            raise err("dataset.test_values", "needs split_by = a grid axis (the values of that axis to hold out)")
        if not isinstance(values, list) or not values or any(v not in grid[by] for v in values) \
                or len(values) == len(grid[by]):
            raise err("dataset.test_values", f"= {values!r} must be a non-empty list of some (not all) values of "
                                             f"grid.{by} = {grid[by]}")
        if "test_fraction" in ds:
            raise err("dataset.test_values", "and dataset.test_fraction are both given; give one")
    return {"split_by": by, "test_values": values}


def parse_spec(doc: dict, source: str = "<string>", base_dir: str | Path = ".") -> SweepSpec:
    """Check a sweep spec (a parsed TOML document) and return it; relative paths from ``base_dir``."""
    def err(key, msg):
        return SweepSpecError(f"{source}: {key} {msg}")

    def table(name, allowed=None, required=False):
        t = doc.get(name, {})
        if name not in doc and required:
            raise err(f"[{name}]", "is missing")
        if not isinstance(t, dict):
            raise err(f"[{name}]", "must be a table")
        if allowed is not None and set(t) - allowed:
            raise err(f"[{name}]", f"has unknown key(s) {sorted(set(t) - allowed)}; allowed {sorted(allowed)}")
        return t

    unknown = set(doc) - TOP_KEYS
    if unknown:
        raise err("top level", f"has unknown table(s) {sorted(unknown)}; allowed {sorted(TOP_KEYS)}")
    scenario = _scenario_of(table("sweep", {"scenario", "description"}, required=True), base_dir, err)
    grids, grid_settings = _grids_of(doc.get("grid"), err)
    grid = _union(grids)
    template = _template_channels(scenario, err)
    _check_knobs_once(grid, template, err)
    analysis = _analysis_of(table("analysis", ANALYSIS_KEYS, required=True), template, err)
    noise = _noise_of(table("noise", NOISE_KEYS), analysis, err)
    sim = table("simulation")
    dataset = _dataset_of(table("dataset", DATASET_KEYS), "dataset" in doc, grid, err)
    out = table("output", {"dir"})
    output_dir = Path(out["dir"]) if "dir" in out else None
    transfer = table("report", {"transfer"}).get("transfer", False)
    if not isinstance(transfer, bool):
        raise err("[report] transfer", f"= {transfer!r} must be true or false")
    return SweepSpec(source=source, scenario=scenario, grid={k: list(v) for k, v in grid.items()},
                     grids=tuple({k: list(v) for k, v in g.items()} for g in grids),
                     grid_settings=tuple(_grid_noise(g, analysis, _grid_err(err, k) if len(grids) > 1 else err)
                                         for k, g in enumerate(grid_settings)), **noise,
                     **analysis, simulation=dict(sim), dataset=dataset, output_dir=output_dir,
                     transfer=transfer)


def _scenario_of(sweep: dict, base_dir, err) -> str:
    """``[sweep] scenario``: a shipped scenario's name, or the path of a file (relative to the spec)."""
    scenario = sweep.get("scenario")
    if not isinstance(scenario, str) or not scenario:
        raise err("sweep.scenario", "must be a shipped scenario name or a path to a scenario .toml file")
    if scenario.endswith(".toml") or "/" in scenario:
        p = Path(scenario)
        scenario = str(p if p.is_absolute() else Path(base_dir) / p)
        if not Path(scenario).is_file():
            raise err("sweep.scenario", f"= {sweep['scenario']!r}: no such file {scenario}")
    return scenario


#: what a [[grid]] table may set for its own points besides its axes: the logged duration of their runs (s),
#: the record lengths of their methods (s) and their SNRs (dB; a list, as [noise] snr_db); the map gives its
#: few 60 s runs their own lengths and SNRs, so that the long records cost only where they are asked for
GRID_SETTINGS = ("duration_s", "record_lengths_s", "snr_db", "presets")


def _grids_of(grid, err) -> tuple:
    """``[grid]`` (one table) or ``[[grid]]`` (an array of tables, each a grid), each checked by
    :func:`_grid_of`; a key of ``[[grid]]`` number ``k`` is named ``grid[k].axis`` in messages. Returns (the
    grids, their settings)."""
    if grid is None:
        raise err("[grid]", "is missing")
    if isinstance(grid, dict):
        if set(GRID_SETTINGS) & set(grid):
            raise err("[grid]", f"sets {sorted(set(GRID_SETTINGS) & set(grid))}: only a [[grid]] table of several "
                                "grids has settings of its own (one grid takes [simulation], [analysis] and [noise])")
        return [_grid_of(grid, err)], [{}]
    if not isinstance(grid, list) or not grid or not all(isinstance(g, dict) for g in grid):
        raise err("[grid]", "must be a table of axes, or [[grid]] tables (several grids whose points are joined)")
    grids, settings = [], []
    for k, g in enumerate(grid):
        err_k = _grid_err(err, k)
        own = {key: g[key] for key in GRID_SETTINGS if key in g}
        grids.append(_grid_of({a: v for a, v in g.items() if a not in own}, err_k))
        settings.append(_grid_settings(own, err_k))
    return grids, settings


def _grid_err(err, k: int):
    """``err`` naming the keys of [[grid]] table number ``k`` as ``grid[k].key``."""
    def err_k(key, msg):
        return err(key.replace("grid", f"grid[{k}]", 1) if key.startswith(("grid", "[grid")) else key, msg)
    return err_k


def _grid_settings(own: dict, err) -> dict:
    """One [[grid]] table's :data:`GRID_SETTINGS`, checked as [simulation], [analysis] and [noise] check them."""
    out = {}
    if "duration_s" in own:
        d = own["duration_s"]
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not (math.isfinite(d) and d > 0):
            raise err("grid.duration_s", f"= {d!r} must be a positive number of seconds")
        out["duration_s"] = float(d)
    if "record_lengths_s" in own:
        out["record_lengths_s"] = _record_lengths(own["record_lengths_s"], True,
                                                  lambda key, msg: err(key.replace("analysis", "grid"), msg))
    out.update({k: own[k] for k in ("snr_db", "presets") if k in own})   # checked with the channels, _grid_noise
    return out


def _grid_noise(settings: dict, analysis: dict, err) -> dict:
    """A grid's own ``snr_db`` and ``presets`` checked as [noise]'s (:func:`_noise_of`, which needs the
    channels): ``snr_db`` -> the union of its axes and ``channel_snrs_db`` (None: one list for every channel)."""
    if "snr_db" not in settings and "presets" not in settings:
        return settings
    out = dict(settings)
    # presets = {} in a grid: none for its points (the spec's apply where a grid says nothing)
    given = {k: settings[k] for k in ("snr_db", "presets") if k in settings and settings[k] != {}}
    noise = _noise_of(given, analysis, lambda key, msg: err(key.replace("noise", "grid"), msg))
    if "snr_db" in settings:
        out["snr_db"], out["channel_snrs_db"] = noise["snrs_db"], noise["channel_snrs_db"]
    if "presets" in settings:
        out["presets"] = noise["presets"] if "presets" in given else {}
    return out


def _union(grids: list) -> dict:
    """Every axis of the grids with the distinct values of all of them, in the order first met."""
    out: dict = {}
    for g in grids:
        for axis, values in g.items():
            have = out.setdefault(axis, [])
            have += [v for v in values if not any(repr(v) == repr(h) for h in have)]
    return out


def _grid_of(grid: dict, err) -> dict:
    """``[grid]``: its axes (case knobs or qualified FMU parameters), each a non-empty list of distinct values."""
    if not grid:
        raise err("[grid]", "needs at least one axis (a Case knob or an FMU parameter alias.name)")
    for axis, values in grid.items():
        if axis not in CASE_AXES and axis.count(".") != 1:
            raise err(f"grid.{axis}", f"is neither a case axis ({', '.join(CASE_AXES)}) nor a qualified FMU "
                                      "parameter alias.name")
        if not isinstance(values, list) or not values:
            raise err(f"grid.{axis}", "must be a non-empty list of values")
        if any(isinstance(v, (dict, list)) for v in values):
            raise err(f"grid.{axis}", "values must be numbers, strings or booleans")
        if len({repr(v) for v in values}) != len(values):
            raise err(f"grid.{axis}", f"= {values} repeats a value")
    if "load" in grid and "gear_torque_Nm" in grid:
        raise err("grid", "gives both load and gear_torque_Nm; a case has one or the other")
    return grid


def _template_channels(scenario: str, err):
    """The channel roles of the sweep's scenario (:mod:`cemg.study.channels`)."""
    from cemg.study.case import CaseError, shipped_scenario
    from cemg.study.channels import channels_of_doc

    try:
        path = shipped_scenario(scenario)
        return channels_of_doc(tomllib.loads(path.read_text()), str(path))
    except (CaseError, CemgError, tomllib.TOMLDecodeError) as exc:
        raise err("sweep.scenario", f"= {scenario!r}: {exc}") from None


def _check_knobs_once(grid: dict, channels, err) -> None:
    """A grid that sets one FMU parameter twice, through a case knob and as a parameter axis
    (``V_ll_V`` and ``"electrical.V_ll"``), is refused: the parameter would silently win over the label."""
    from cemg.study.case import CASE_WRITES
    from cemg.study.channels import alias_of

    knobs = [a for a in grid if a in CASE_AXES]
    if not knobs:
        return
    for (role, name), knob in CASE_WRITES.items():
        fmu_var = getattr(channels, role)
        if fmu_var is None:
            continue
        axis = f"{alias_of(fmu_var)}.{name}"
        setter = knob if knob in grid else (None if knob else knobs[0])
        if axis in grid and setter is not None:
            raise err("grid", f"sets {axis} twice: by the case knob grid.{setter} (the case writes {name}) and "
                              f"by the axis grid.\"{axis}\"; give one of them")


def _noise_of(noise: dict, analysis: dict, err) -> dict:
    """``[noise]`` as the :class:`SweepSpec` fields it sets: the SNR axes (dB; +inf: noise-free), one list
    for every channel or a table by channel name (``channel_snrs_db``), the seed indices and the
    measurement presets by channel (``[analysis]`` parsed first: the channels and ``methods``)."""
    channels = analysis["channels"]
    given = noise.get("snr_db", [-10.0, 10.0])
    if isinstance(given, dict):
        if set(given) != set(channels):
            raise err("noise.snr_db", f"table has the channel(s) {sorted(given)}; it needs one SNR list for "
                                      f"each channel of analysis.channels, {sorted(channels)}")
        by_channel = {c: _snr_list(given[c], err, f"noise.snr_db.{c}") for c in channels}
        snrs = tuple(sorted(set().union(*by_channel.values())))
    else:
        by_channel, snrs = None, _snr_list(given, err, "noise.snr_db")
    seeds = noise.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise err("noise.seeds", f"= {seeds} must be >= 1 (a count) or a list of distinct integers")
        seeds = tuple(range(seeds))
    elif isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                    for s in seeds) and len(set(seeds)) == len(seeds):
        seeds = tuple(seeds)
    else:
        raise err("noise.seeds", f"= {seeds!r} must be a count >= 1 or a non-empty list of distinct integers >= 0")
    presets = _presets_of(noise.get("presets"), analysis, err)
    return {"snrs_db": snrs, "channel_snrs_db": by_channel, "seeds": seeds, "presets": presets}


def _snr_list(values, err, key: str) -> tuple:
    """One SNR axis: a non-empty list of distinct dB values (or "inf")."""
    if not isinstance(values, list) or not values:
        raise err(key, f"= {values!r} must be a non-empty list of dB values (or a table of such lists by "
                       "channel name)")
    snrs = tuple(_snr(v, lambda _, msg: err(key, msg)) for v in values)
    if len(set(snrs)) != len(snrs):
        raise err(key, f"= {list(values)} repeats a value")
    return snrs


def _presets_of(presets, analysis: dict, err) -> dict:
    """``[noise] presets``: channel name -> the names of its measurement chains
    (:data:`cemg.analysis.sensors.PRESET_CHAINS`), each chain's quantity that of the channel's role
    (:data:`PRESET_QUANTITY`); only with ``methods = true`` (a preset's rows are methods rows)."""
    from cemg.analysis.sensors import PRESET_CHAINS

    if presets is None:
        return {}
    channels = analysis["channels"]
    if not isinstance(presets, dict) or not presets:
        raise err("noise.presets", f"= {presets!r} must be a table channel name = [preset names], channels "
                                   f"{sorted(channels)}, presets {sorted(PRESET_CHAINS)}")
    if not analysis["methods"]:
        raise err("noise.presets", "needs analysis.methods = true (a measurement preset's record goes to the "
                                   "diagnosis methods, not to the VMD chain)")
    out = {}
    for channel, names in presets.items():
        key = f"noise.presets.{channel}"
        if channel not in channels:
            raise err(key, f"names no channel of analysis.channels; allowed {sorted(channels)}")
        quantity = PRESET_QUANTITY.get(channel)
        allowed = sorted(n for n, c in PRESET_CHAINS.items() if c.quantity == quantity)
        if not isinstance(names, list) or not names or len(set(map(repr, names))) != len(names):
            raise err(key, f"= {names!r} must be a non-empty list of distinct preset names; allowed {allowed}")
        for name in names:
            if name not in PRESET_CHAINS:
                raise err(key, f"has {name!r}, no measurement preset; allowed {allowed}")
            if PRESET_CHAINS[name].quantity != quantity:
                what = f"the {channel} channel carries no {PRESET_CHAINS[name].quantity}" if quantity is None else \
                    f"the {channel} channel is measured as {quantity}"
                raise err(key, f"has {name!r}, a chain that measures {PRESET_CHAINS[name].quantity}, but {what}; "
                               f"allowed {allowed}")
        out[channel] = tuple(names)
    return out


def _check_snr_axes(spec: "SweepSpec", err) -> None:
    """Every SNR of every channel's axis in range, and ``snrs_db`` the union of the per-channel axes (a
    spec changed in code must change both, or the sweep would run axes the spec no longer states)."""
    for v in spec.snrs_db:
        _snr(v, err)
    if spec.channel_snrs_db is None:
        return
    if spec.dataset is not None:
        raise err("noise.snr_db", "is a table by channel, and [dataset] needs one SNR axis for all its channels "
                                  "(a window row holds every channel at one SNR); give one list, or no [dataset]")
    if set(spec.channel_snrs_db) != set(spec.channels):
        raise err("noise.snr_db", f"table has the channel(s) {sorted(spec.channel_snrs_db)}; it needs one SNR "
                                  f"list for each channel of analysis.channels, {sorted(spec.channels)}")
    for c, snrs in spec.channel_snrs_db.items():
        for v in snrs:
            _snr(v, lambda _, msg: err(f"noise.snr_db.{c}", msg))
    union = set().union(*map(set, spec.channel_snrs_db.values()))
    if union != set(spec.snrs_db):
        raise err("noise.snr_db", f"= {list(spec.snrs_db)} is not the union of the per-channel SNR axes "
                                  f"{spec.channel_snrs_db}; change channel_snrs_db with it")


def _analysis_of(ana: dict, template, err) -> dict:
    """``[analysis]`` as the :class:`SweepSpec` fields it sets; the angle channel defaults to the
    scenario's (its ``[channels] angle``)."""
    channels = ana.get("channels")
    if isinstance(channels, list) and channels and all(isinstance(c, str) for c in channels):
        channels = {c: c for c in channels}
    if not isinstance(channels, dict) or not channels or not all(isinstance(v, str) for v in channels.values()):
        raise err("analysis.channels", "must be a non-empty list of logged variables alias.name, or a table "
                                       "name = \"alias.name\"")
    for name, col in channels.items():
        if col.count(".") != 1:
            raise err("analysis.channels", f"entry {col!r} must be a qualified variable alias.name")
    K = _vmd_K(ana.get("vmd_K", 5), err)
    ppr = _points_per_rev(ana.get("points_per_rev", 4000), err, "analysis.points_per_rev")
    vmd_options = vmd_options_of(ana, err)
    require = ana.get("require_vmd_convergence", False)
    if not isinstance(require, bool):
        raise err("analysis.require_vmd_convergence", f"= {require!r} must be true or false")
    angle = ana.get("angle_channel", template.angle)
    if not isinstance(angle, str) or angle.count(".") != 1:
        raise err("analysis.angle_channel", f"= {angle!r} must be a qualified variable alias.name (rad)"
                  + ("; the scenario's [channels] declares no angle" if angle is None else ""))
    mesh_order = ana.get("mesh_order")
    if mesh_order is not None and (isinstance(mesh_order, bool) or not isinstance(mesh_order, int) or mesh_order < 1):
        raise err("analysis.mesh_order", f"= {mesh_order!r} must be a positive integer (teeth on the averaged shaft)")

    from cemg.analysis.noise import REFERENCES

    snr_reference = ana.get("snr_reference", "as_given")
    if snr_reference not in REFERENCES:
        raise err("analysis.snr_reference", f"= {snr_reference!r}; allowed {list(REFERENCES)}")
    methods = ana.get("methods", False)
    if not isinstance(methods, bool):
        raise err("analysis.methods", f"= {methods!r} must be true or false")
    chain = ana.get("chain", True)
    if not isinstance(chain, bool) or not (chain or methods):
        raise err("analysis.chain", f"= {chain!r} must be true or false, and true unless methods = true")
    lengths = _record_lengths(ana.get("record_lengths_s"), methods, err)
    return dict(channels=dict(channels), K=K, vmd_options=vmd_options, require_vmd_convergence=require,
                points_per_rev=ppr, angle_channel=angle, mesh_order=mesh_order, snr_reference=snr_reference,
                methods=methods, chain=chain, record_lengths_s=lengths)


def _dataset_of(ds: dict, given: bool, grid: dict, err) -> dict | None:
    """``[dataset]`` with its defaults (None: no data set)."""
    if not ds.get("enabled", given):
        return None
    dataset = {"points_per_rev": ds.get("points_per_rev", 1024), "test_fraction": ds.get("test_fraction", 0.25),
               "split_seed": ds.get("split_seed", 0), "max_revolutions": ds.get("max_revolutions")}
    _points_per_rev(dataset["points_per_rev"], err, "dataset.points_per_rev")
    tf = dataset["test_fraction"]
    if isinstance(tf, bool) or not isinstance(tf, (int, float)) or not 0.0 <= tf < 1.0:
        raise err("dataset.test_fraction", f"= {tf!r} must be a number in [0, 1)")
    if isinstance(dataset["split_seed"], bool) or not isinstance(dataset["split_seed"], int):
        raise err("dataset.split_seed", f"= {dataset['split_seed']!r} must be an integer")
    mr = dataset["max_revolutions"]
    if mr is not None and (isinstance(mr, bool) or not isinstance(mr, int) or mr < 1):
        raise err("dataset.max_revolutions", f"= {mr!r} must be a positive integer")
    dataset.update(_split(ds, grid, err))
    return dataset
