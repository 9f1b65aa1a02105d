"""A ``Case``: the physical knobs of one operating point, and the scenario and stiffness table it produces.

The data flow starts here (``docs/architecture.md``): a case -> its mesh stiffness table (a shipped
reference table when one matches, else generated on demand into the per-user cache) and its scenario
(a shipped template with the case's values put in) -> the FMUs -> results whose metadata carries the
case's labels (the scenario's ``[labels]`` table, which the master copies unchanged).

Knobs (units in the names):

* ``crack_percent``: root crack level of pinion tooth 0, % (0 = healthy);
* ``crack_start``: where the crack starts: ``"iso30_fillet"`` (default), the ISO 6336-3 30 deg tangent point
  of the fillet, where root cracks start; ``"base_circle"``, the start of Tian (2004) and Chen & Shao (2011);
* ``crack_angle_deg``: angle of the straight crack from the tooth centreline towards the tip, deg in (0, 180)
  (default 45: the crack of Tian 2004, ``"tian45"``, of the shipped tables; 90: perpendicular to the centreline;
  above 90: towards the root). A case with another angle gets its table generated into the cache and the labels
  ``crack_angle_deg`` and ``crack_geometry`` (absent for the default geometry, so that its labels and cache keys stay
  those of the reference study);
* ``crack_path``: ``"straight"`` (default: the straight crack at ``crack_angle_deg``) or ``"lefm"``: the path grown
  from the crack start by maximum-tangential-stress steps of 0.25 mm on the project's FE (docs/crack_model.md,
  ``cemg.stiffness.lefm``; its direction is its own, so ``crack_angle_deg`` stays at its default). Not the
  default: the table is generated into the cache, the name gets ``_lefm`` (with a crack) and the labels
  ``crack_path`` and ``crack_geometry``;
* ``load``: a load preset of the reference study (``"25lb"``, ``"50lb"``: brake torques of 25 and 50
  lbf.in on the gear shaft), or ``gear_torque_Nm`` given directly (then ``load`` is None);
* ``V_ll_V``, ``f_s_Hz``: supply line-to-line RMS voltage and frequency (None: the template's);
* ``speed_Hz``: the commanded shaft (pinion) speed, Hz (None: the template's). With a drive (the template's FMU
  with a ``w_ref`` input, ``InverterDrive``) it is the speed reference ``w_ref = 2 pi speed_Hz`` (V/f: the
  synchronous speed of the frequency it sets, the shaft runs below it by the slip; FOC: the speed held), and the
  motor's sinusoidal hold and the drive's ``f_hold`` move to the electrical frequency ``(P/2) speed_Hz``. On a
  grid supply (no drive) the supply frequency becomes ``(P/2) speed_Hz`` and its voltage follows the V/f line
  of the template's voltage and frequency up to that voltage (constant flux below the template's frequency,
  constant voltage above it, as a drive's base speed does; Bose, *Modern Power Electronics and AC Drives*,
  ch. 8): a variable-frequency supply. Not with ``f_s_Hz`` (it sets the same frequency);
* ``friction_mu``: the sliding friction coefficient of the gear pair's teeth (the GearPair parameter ``mu``;
  None: the template's, else the FMU's default);
* ``template``: the scenario the case is put into (a shipped scenario name or a path); a sweep grid may vary it
  (``template = ["dol", "vf_drive", "foc_drive"]``: the supply);
* ``table``: a mesh stiffness table of one's own (a path, or a file name of the GearPair FMU's resources/)
  instead of the model's; its header's crack level must be ``crack_percent``;
* transmission-error faults of pinion tooth 0 (docs/faults.md; all zero by default, and then absent from the
  labels, the name and the cache keys): ``spall_depth_um``, ``spall_length_mm`` (along the path of contact),
  ``spall_position_mm`` (its centre, from the pitch point along the line of action, positive towards the
  recess), ``pitch_error_um``, ``missing_tooth``, ``broken_tooth`` (written into the case's table, generated
  into the cache; a broken tooth is a root crack run through the tooth, which takes the tooth off above its crack
  mouth: the table of the missing tooth, docs/faults.md);
  ``pinion_runout_um``, ``gear_runout_um`` (GearPair parameters).

A table that cannot be found is a :class:`CaseError` naming the case and every path searched; nothing
falls back to another table (the square-wave tables are used only where a scenario names them).
"""
from __future__ import annotations

import hashlib
import math
import os
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

from cemg.cosim.scenario import Scenario, ScenarioError, scenario_from_doc
from cemg.fmus.builder import cache_dir
from cemg.stiffness.model import LOAD_PRESETS_NM
from cemg.stiffness.table_file import REFERENCE_DIR, TableNotFoundError, read_table, resolve_table
from cemg.errors import CemgError
from cemg.study.channels import alias_of, channels_of_doc, role

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
#: the case's crack starts and the ``StiffnessOptions.crack_start`` each one is
CRACK_STARTS = {"iso30_fillet": "iso30", "base_circle": "base"}
#: the crack angle of the shipped tables: Tian's (2004) crack at 45 deg to the centreline, towards the tip
DEFAULT_CRACK_ANGLE_DEG = 45.0
#: the case's crack paths (``StiffnessOptions.crack_path``); the first, a straight crack, is the default
CRACK_PATHS = ("straight", "lefm")
DEFAULT_CRACK_PATH = CRACK_PATHS[0]

#: the FMU parameters a case writes into its template: (the channel role whose FMU holds it, parameter) -> the
#: knob that sets it (None: every case writes it). A sweep grid may not set one of them again as a parameter axis.
CASE_WRITES = {("current", "V_ll"): "V_ll_V", ("current", "f_s"): "f_s_Hz", ("angle", "T_L"): None,
               ("angle", "w_m0"): None, ("angle", "stiffness_table"): None, ("angle", "mu"): "friction_mu"}
#: the drive FMU's input of the speed reference (rad/s): a template whose FMU has it is drive-fed
SPEED_REFERENCE_INPUT = "w_ref"

# Initial speed guess (only shortens the settling; the settle time absorbs the rest): slip of the default
# 5 hp machine against the gear-shaft torque, a straight line through the equivalent-circuit slips of the two
# reference loads (0.235 % at 2.825 N.m, 0.403 % at 5.649 N.m; the offset is the rotor's viscous loss).
_SLIP_AT_ZERO, _SLIP_PER_NM = 0.067e-2, 0.0595e-2


class CaseError(CemgError, ValueError):
    """A case with a value out of range, or whose table cannot be found or made; the message names the case."""


def shipped_file(folder: Path, name_or_path: str | Path, what: str, error=ValueError) -> Path:
    """A file shipped in ``folder`` by name (``"default"`` -> ``folder/default.toml``) or a path to a
    ``.toml`` file; ``error`` (naming ``what`` and the shipped names) when there is no such file."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.parent != Path("."):
        if not p.is_file():
            raise error(f"{what} file {p} does not exist")
        return p
    path = folder / f"{name_or_path}.toml"
    if not path.is_file():
        names = sorted(f.stem for f in folder.glob("*.toml"))
        raise error(f"no shipped {what} {str(name_or_path)!r}; shipped: {names}, or give a path to a .toml file")
    return path


def shipped_scenario(name_or_path: str | Path) -> Path:
    """A shipped scenario by name (``"default"``, ``"crack40_50lb"``) or a path to a scenario file."""
    return shipped_file(SCENARIO_DIR, name_or_path, "scenario", CaseError)


# ---- transmission-error faults (docs/faults.md) ----
#: the Case fields of faults written into the stiffness table, with their name tags (value, unit)
TABLE_FAULTS = {"spall_depth_um": "sp", "spall_length_mm": "L", "spall_position_mm": "at", "pitch_error_um": "pe",
                "missing_tooth": "missing", "broken_tooth": "broken"}
#: the runout fields and the GearPair parameters (m) they set
RUNOUT_FAULTS = {"pinion_runout_um": "pinion_runout", "gear_runout_um": "gear_runout"}
FAULT_FIELDS = tuple(TABLE_FAULTS) + tuple(RUNOUT_FAULTS)
_FAULT_RANGES = {"spall_depth_um": (0.0, 1000.0), "spall_length_mm": (0.0, 100.0),
                 "spall_position_mm": (-100.0, 100.0), "pitch_error_um": (-1000.0, 1000.0),
                 "pinion_runout_um": (0.0, 10000.0), "gear_runout_um": (0.0, 10000.0)}


class _ToothFaultFields:
    """The fault plumbing of :class:`Case` (its fields are declared there, after the crack knobs): checks,
    name tags and the faulted table in the cache."""

    def _check_faults(self) -> None:
        for name, (lo, hi) in _FAULT_RANGES.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and lo <= v <= hi):
                raise CaseError(f"case: {name} = {v!r} must be a number in [{lo:g}, {hi:g}]")
        for name in ("missing_tooth", "broken_tooth"):
            if not isinstance(getattr(self, name), bool):
                raise CaseError(f"case: {name} = {getattr(self, name)!r} must be true or false")
        if self.spall_depth_um and not self.spall_length_mm > 0:
            raise CaseError(f"case: spall_depth_um = {self.spall_depth_um:g} needs spall_length_mm > 0")
        if not self.spall_depth_um and (self.spall_length_mm or self.spall_position_mm):
            raise CaseError("case: spall_length_mm and spall_position_mm need spall_depth_um > 0")
        if self.missing_tooth and (self.spall_depth_um or self.pitch_error_um):
            raise CaseError("case: a missing tooth has no spall or pitch error (give missing_tooth or those, not both)")
        if self.broken_tooth and (self.missing_tooth or self.spall_depth_um or self.pitch_error_um):
            raise CaseError("case: a broken tooth has no spall or pitch error and is not also missing (give "
                            "broken_tooth alone)")

    def _fault_present(self, name: str) -> bool:
        """A fault field that counts: not zero, or the length and position of a spall that is there (0 mm is
        then a position)."""
        return bool(getattr(self, name)) or (name in ("spall_length_mm", "spall_position_mm")
                                             and bool(self.spall_depth_um))

    def _fault_name(self, fields: dict) -> str:
        """The name tags of the faults among ``fields`` that are present (``_sp20L1at0``, ``_missing``, ``_ro10``)."""
        tags = {"pinion_runout_um": "rop", "gear_runout_um": "rog"}
        out = ""
        for name in fields:
            v = getattr(self, name)
            if v is True:
                out += f"_{TABLE_FAULTS[name]}"
            elif self._fault_present(name):
                out += f"_{tags.get(name, TABLE_FAULTS.get(name))}{v:g}".replace(".", "p").replace("-", "m")
        return out

    def tooth_faults(self):
        """The table faults of this case in SI units (:class:`cemg.stiffness.faults.ToothFaults`)."""
        from cemg.stiffness.faults import ToothFaults

        return ToothFaults(spall_depth_m=self.spall_depth_um / 1e6, spall_length_m=self.spall_length_mm / 1e3,
                           spall_position_m=self.spall_position_mm / 1e3, pitch_error_m=self.pitch_error_um / 1e6,
                           missing_tooth=self.missing_tooth, broken_tooth=self.broken_tooth)

    def _faulted_table(self) -> Path:
        """The case's table without faults, with the tooth faults written in (stiffness/faults.py), in the cache
        under a key of that table's content and the faults."""
        from dataclasses import replace

        from cemg.stiffness.faults import FaultError, apply_faults
        from cemg.stiffness.table_file import write_table

        healthy = replace(self, **{name: type(getattr(self, name))() for name in TABLE_FAULTS})
        try:
            base = resolve_table(healthy.stiffness_table())
        except TableNotFoundError as exc:
            raise CaseError(f"case {self.name}: {exc}") from None
        faults = self.tooth_faults()
        key = hashlib.sha256(repr((hashlib.sha256(base.read_bytes()).hexdigest(), faults,
                                   _stiffness_code_hash())).encode()).hexdigest()[:16]
        path = cache_dir() / "stiffness" / f"tvms_{self._mesh_name}_{key}.txt"
        if path.is_file():
            return path
        try:
            table = apply_faults(read_table(base), faults)
        except FaultError as exc:
            raise CaseError(f"case {self.name}: {exc}") from None
        partial = path.with_name(f"{path.name}.{os.getpid()}.part")
        write_table(partial, table)
        partial.replace(path)
        return path


@dataclass(frozen=True)
class Case(_ToothFaultFields):
    crack_percent: float = 0.0
    load: str | None = None          # default (neither load nor gear_torque_Nm given): "25lb"
    gear_torque_Nm: float | None = None
    crack_start: str = "iso30_fillet"
    V_ll_V: float | None = None
    f_s_Hz: float | None = None
    speed_Hz: float | None = None
    friction_mu: float | None = None
    template: str = "default"
    table: str | None = None
    crack_angle_deg: float = DEFAULT_CRACK_ANGLE_DEG
    crack_path: str = DEFAULT_CRACK_PATH
    # ---- transmission-error faults (docs/faults.md; FAULT_FIELDS above), zero = absent ----
    spall_depth_um: float = 0.0
    spall_length_mm: float = 0.0
    spall_position_mm: float = 0.0
    missing_tooth: bool = False
    pinion_runout_um: float = 0.0
    gear_runout_um: float = 0.0
    pitch_error_um: float = 0.0
    broken_tooth: bool = False

    def __post_init__(self):
        self._check_faults()
        if isinstance(self.crack_percent, bool) or not isinstance(self.crack_percent, (int, float)) \
                or not 0.0 <= self.crack_percent <= 100.0:
            raise CaseError(f"case: crack_percent = {self.crack_percent!r} must be a number in [0, 100] %")
        if self.broken_tooth and self.crack_percent:
            raise CaseError(f"case: broken_tooth with crack_percent = {self.crack_percent:g}: a broken tooth is the "
                            "crack run through the tooth, so give crack_percent = 0 (100 % is a crack that reaches "
                            "the centreline and still carries; cemg docs faults)")
        if self.crack_start not in CRACK_STARTS:
            raise CaseError(f"case: crack_start = {self.crack_start!r}; allowed: {list(CRACK_STARTS)}")
        if isinstance(self.crack_angle_deg, bool) or not isinstance(self.crack_angle_deg, (int, float)) \
                or not 0.0 < self.crack_angle_deg < 180.0:
            raise CaseError(f"case: crack_angle_deg = {self.crack_angle_deg!r} must be a number in (0, 180) deg "
                            "(from the tooth centreline towards the tip; 45 = Tian 2004)")
        if self.crack_path not in CRACK_PATHS:
            raise CaseError(f"case: crack_path = {self.crack_path!r}; allowed: {list(CRACK_PATHS)}")
        if self.crack_path != DEFAULT_CRACK_PATH and self.crack_angle_deg != DEFAULT_CRACK_ANGLE_DEG:
            raise CaseError(f"case: crack_angle_deg = {self.crack_angle_deg!r} with crack_path = "
                            f"{self.crack_path!r}: the angle is the straight crack's; a grown path takes its own "
                            "direction (leave crack_angle_deg at 45)")
        if self.load is not None and self.gear_torque_Nm is not None:
            raise CaseError(f"case: give either load (one of {sorted(LOAD_PRESETS_NM)}) or gear_torque_Nm, not both")
        if self.load is None and self.gear_torque_Nm is None:
            object.__setattr__(self, "load", "25lb")
        if self.load is not None and self.load not in LOAD_PRESETS_NM:
            raise CaseError(f"case: load = {self.load!r}; allowed presets: {sorted(LOAD_PRESETS_NM)} "
                            "(or give gear_torque_Nm)")
        if self.gear_torque_Nm is not None and not (isinstance(self.gear_torque_Nm, (int, float))
                                                    and 0.0 < self.gear_torque_Nm < 1e4):
            raise CaseError(f"case: gear_torque_Nm = {self.gear_torque_Nm!r} must be a number in (0, 1e4) N.m")
        for name in ("V_ll_V", "f_s_Hz", "speed_Hz"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                                      and v > 0):
                raise CaseError(f"case: {name} = {v!r} must be a positive number")
        if self.speed_Hz is not None and self.f_s_Hz is not None:
            raise CaseError(f"case: speed_Hz = {self.speed_Hz:g} with f_s_Hz = {self.f_s_Hz:g}: both set the supply "
                            "frequency; give one of them")
        mu = self.friction_mu
        if mu is not None and (isinstance(mu, bool) or not isinstance(mu, (int, float)) or not 0.0 <= mu <= 1.0):
            raise CaseError(f"case: friction_mu = {mu!r} must be a number in [0, 1] (the teeth's sliding friction "
                            "coefficient)")

    @property
    def torque_Nm(self) -> float:
        """Brake torque on the gear shaft, N.m."""
        return LOAD_PRESETS_NM[self.load] if self.load is not None else float(self.gear_torque_Nm)

    @property
    def name(self) -> str:
        """Crack, crack start (where it matters), load and every supply knob given (``_V380``, ``_f60Hz``),
        so that two cases that differ in a knob never share a name."""
        supply = "".join(f"_{tag}{v:g}{unit}".replace(".", "p")
                         for tag, v, unit in (("V", self.V_ll_V, ""), ("f", self.f_s_Hz, "Hz"),
                                              ("n", self.speed_Hz, "Hz"), ("mu", self.friction_mu, ""))
                         if v is not None)
        template = "" if self.template == "default" else f"_{Path(self.template).stem}"
        return self._mesh_name + self._fault_name(RUNOUT_FAULTS) + supply + template

    @property
    def _mesh_name(self) -> str:
        """The knobs of the mesh stiffness table (crack, crack start and angle, load): its file name in the cache."""
        crack = f"{self.crack_percent:g}".replace(".", "p")
        load = self.load if self.load is not None else f"{self.torque_Nm:g}Nm".replace(".", "p")
        start = f"_{self.crack_start}" if self.crack_percent > 0 and self.crack_start != "iso30_fillet" else ""
        angle = (f"_a{self.crack_angle_deg:g}".replace(".", "p")
                 if self.crack_percent > 0 and self.crack_angle_deg != DEFAULT_CRACK_ANGLE_DEG else "")
        path = f"_{self.crack_path}" if self.crack_percent > 0 and self.crack_path != DEFAULT_CRACK_PATH else ""
        return f"crack{crack.zfill(2)}{start}{angle}{path}{self._fault_name(TABLE_FAULTS)}_{load}"

    def labels(self) -> dict:
        """What the results of this case are labelled with (the scenario's ``[labels]``)."""
        d = {k: v for k, v in asdict(self).items()
             if v is not None and not (k in FAULT_FIELDS and not self._fault_present(k))}
        if self.crack_angle_deg == DEFAULT_CRACK_ANGLE_DEG:
            d.pop("crack_angle_deg")
        if self.crack_path == DEFAULT_CRACK_PATH:
            d.pop("crack_path")
        if not self._default_geometry:
            d["crack_geometry"] = self._crack().geometry
        d.update(case=self.name, gear_torque_Nm=self.torque_Nm)
        d.update(zip(("fault_type", "fault_size", "fault_size_unit"), self.fault()))
        return d

    def fault(self) -> tuple[str, float, str]:
        """(fault type, size, the size's unit) of this case, the map's fault label: ``("healthy", 0, "")``;
        a crack ``("crack_straight_45deg", 60, "%")`` (Tian's crack of the shipped tables), ``"crack_straight_<a>deg"``
        at another angle, ``"crack_lefm"``; ``("missing_tooth" or "broken_tooth", 1, "tooth")``; ``("spall", depth,
        "um")``; ``("pinion_runout" or "gear_runout", runout, "um")``; ``("pitch_error", |error|, "um")``; and
        ``("mixed", 0, "")`` for several faults at once (the map compares one fault type with the healthy case)."""
        found = []
        if self.crack_percent > 0:
            kind = "crack_lefm" if self.crack_path == "lefm" else f"crack_straight_{self.crack_angle_deg:g}deg"
            found.append((kind.replace(".", "p"), float(self.crack_percent), "%"))
        found += [(name, 1.0, "tooth") for name in ("missing_tooth", "broken_tooth") if getattr(self, name)]
        found += [(name.removesuffix("_um").removesuffix("_depth"), abs(float(getattr(self, name))), "um")
                  for name in ("spall_depth_um", "pinion_runout_um", "gear_runout_um", "pitch_error_um")
                  if getattr(self, name)]
        if not found:
            return "healthy", 0.0, ""
        return found[0] if len(found) == 1 else ("mixed", 0.0, "")

    @property
    def _default_geometry(self) -> bool:
        """The crack geometry of the shipped tables and the reference study: Tian's straight crack at 45 deg."""
        return self.crack_angle_deg == DEFAULT_CRACK_ANGLE_DEG and self.crack_path == DEFAULT_CRACK_PATH

    # ---- the stiffness table ----
    def _stiffness_options(self):
        from cemg.stiffness import StiffnessOptions

        return StiffnessOptions(crack_start=CRACK_STARTS[self.crack_start], crack_angle_deg=float(self.crack_angle_deg),
                                crack_path=self.crack_path)

    def _crack(self):
        from cemg.stiffness.model import crack_of

        return crack_of(self._stiffness_options(), max(float(self.crack_percent), 1.0))

    def _reference_table(self) -> Path | None:
        """The shipped reference table of this case, if there is one (same crack level and load)."""
        from cemg.stiffness import StiffnessOptions

        if self.load is None or (self.crack_percent > 0
                                 and (CRACK_STARTS[self.crack_start] != StiffnessOptions().crack_start
                                      or self.crack_angle_deg != StiffnessOptions().crack_angle_deg
                                      or self.crack_path != StiffnessOptions().crack_path)):
            return None
        level = f"{self.crack_percent:g}"
        if "." in level:
            return None
        path = REFERENCE_DIR / f"tvms_crack{level.zfill(2)}{'' if self.load == '25lb' else '_' + self.load}.txt"
        return path if path.is_file() else None

    def stiffness_table(self) -> str:
        """The ``stiffness_table`` parameter of this case: the case's own ``table``, else the name of a
        shipped reference table (the GearPair FMU finds it in its resources/), else the path of a table
        generated into the cache; with tooth faults, that table with the faults, generated into the cache."""
        if self.tooth_faults().any:
            return str(self._faulted_table())
        if self.table is not None:
            return str(self.table_path())
        ref = self._reference_table()
        if ref is not None:
            return ref.name
        return str(self._generated_table())

    def _generated_table(self) -> Path:
        from cemg.stiffness import compute_mesh_stiffness
        from cemg.stiffness.table_file import write_table

        path = self._generated_table_path()
        if path.is_file():
            return path
        try:
            options = self._stiffness_options()
            table = compute_mesh_stiffness(float(self.crack_percent), options=options,
                                           gear_torque=self.torque_Nm).to_table()
        except Exception as exc:
            raise CaseError(f"case {self.name}: the mesh stiffness table could not be computed ({exc})") from None
        if self.load is not None:
            table.header["load_preset"] = self.load
        partial = path.with_name(f"{path.name}.{os.getpid()}.part")
        write_table(partial, table)
        partial.replace(path)
        return path

    def _generated_table_path(self) -> Path:
        """Where :meth:`_generated_table` keeps the table: keyed by what determines it; the angle and the path
        enter the key only when they are not the default, so that the default geometry keeps its keys."""
        angle = () if self.crack_angle_deg == DEFAULT_CRACK_ANGLE_DEG else (float(self.crack_angle_deg),)
        grown = () if self.crack_path == DEFAULT_CRACK_PATH else (self.crack_path,)
        key = hashlib.sha256(repr((self.crack_percent, self.crack_start, self.torque_Nm,
                                   _stiffness_code_hash()) + angle + grown).encode()).hexdigest()[:16]
        return cache_dir() / "stiffness" / f"tvms_{self._mesh_name}_{key}.txt"

    # ---- the scenario ----
    def scenario_doc(self, *, duration_s: float | None = None, settle_time_s: float | None = None,
                     log: list | None = None) -> dict:
        """The template's scenario with this case's values (a TOML document as a dict). The gear pair is the
        FMU of the template's angle channel, the motor the FMU of its current channel (its ``[channels]``,
        :mod:`cemg.study.channels`)."""
        template = shipped_scenario(self.template)
        doc = tomllib.loads(template.read_text())
        fmus = doc.get("fmus", {})
        try:
            channels = channels_of_doc(doc, str(template))
            gear_alias = alias_of(role(channels, "angle", f"template {template}"))
            motor_alias = alias_of(role(channels, "current", f"template {template}"))
        except CemgError as exc:   # a [channels] table the parser refuses, or a role it does not declare
            raise CaseError(f"case {self.name}: {exc}") from None
        if gear_alias not in fmus or motor_alias not in fmus:
            raise CaseError(f"case {self.name}: template {template} must have [fmus.{gear_alias}] and "
                            f"[fmus.{motor_alias}], the FMUs of its angle and current channels (it has {sorted(fmus)})")
        gear = fmus[gear_alias].setdefault("parameters", {})
        motor = fmus[motor_alias].setdefault("parameters", {})
        if self.speed_Hz is not None:
            self._set_speed(fmus, motor)
        if self.V_ll_V is not None:
            motor["V_ll"] = float(self.V_ll_V)
        if self.f_s_Hz is not None:
            motor["f_s"] = float(self.f_s_Hz)
        f_s, poles = float(motor.get("f_s", 50.0)), int(motor.get("P", 4))
        gear["T_L"] = self.torque_Nm
        if self.friction_mu is not None:
            gear["mu"] = float(self.friction_mu)
        w_sync = 2.0 * math.pi * f_s / (poles / 2)
        gear["w_m0"] = round(w_sync * (1.0 - (_SLIP_AT_ZERO + _SLIP_PER_NM * self.torque_Nm)), 2)
        gear["stiffness_table"] = self.stiffness_table()
        for field_name, parameter in RUNOUT_FAULTS.items():      # only when given: templates stay unchanged
            if getattr(self, field_name):
                gear[parameter] = float(getattr(self, field_name)) / 1e6
        sim = doc.setdefault("simulation", {})
        sim.pop("output", None)
        sim["description"] = f"case {self.name}"
        if duration_s is not None:
            sim["duration_s"] = float(duration_s)
        if settle_time_s is not None:
            sim["settle_time_s"] = float(settle_time_s)
        if log:
            logged = doc.setdefault("log", {}).setdefault("variables", [])
            logged += [q for q in log if q not in logged]
        doc["labels"] = {**self.labels(), **self._condition_labels(fmus, gear_alias, motor)}
        return doc

    def _drive(self, fmus: dict) -> dict | None:
        """The template's drive FMU (the one with a speed reference input), or None for a grid supply."""
        drives = [f for f in fmus.values() if SPEED_REFERENCE_INPUT in (f.get("inputs") or {})]
        if len(drives) > 1:
            raise CaseError(f"case {self.name}: template {self.template} has {len(drives)} FMUs with a "
                            f"{SPEED_REFERENCE_INPUT} input; one drive is allowed")
        return drives[0] if drives else None

    def _set_speed(self, fmus: dict, motor: dict) -> None:
        """``speed_Hz`` into the template's FMUs (the knob's docstring above): the drive's speed reference and
        hold frequency, or the grid's frequency and its V/f voltage; the motor's hold frequency either way."""
        poles = int(motor.get("P", 4))
        f_e = 0.5 * poles * float(self.speed_Hz)      # electrical frequency of the synchronous speed, Hz
        drive = self._drive(fmus)
        if drive is not None:
            drive["inputs"][SPEED_REFERENCE_INPUT] = 2.0 * math.pi * float(self.speed_Hz)
            params = drive.setdefault("parameters", {})
            if params.get("f_hold", 0.0):     # a sinusoidal hold (f_hold = 0: a zero-order hold, the PWM mode)
                params["f_hold"] = motor["f_s"] = f_e
            return
        v0, f0 = float(motor.get("V_ll", 400.0)), float(motor.get("f_s", 50.0))
        motor["V_ll"] = v0 * min(1.0, f_e / f0)
        motor["f_s"] = f_e

    def _condition_labels(self, fmus: dict, gear_alias: str, motor: dict) -> dict:
        """The operating condition of the case as the map groups it, every value stated even where the case
        leaves it to the template: ``supply`` (the template's name), ``speed_Hz`` (the commanded shaft speed,
        Hz: the drive's speed reference, or the synchronous speed of the grid's frequency) and ``friction_mu``
        (the gear pair's, else its FMU's default)."""
        # after _set_speed: the drive's reference, or the grid's frequency, holds the commanded speed either way
        drive = self._drive(fmus)
        if drive is not None:
            speed = float(drive["inputs"][SPEED_REFERENCE_INPUT]) / (2.0 * math.pi)
        else:
            speed = float(motor.get("f_s", 50.0)) / (0.5 * int(motor.get("P", 4)))
        gear = fmus[gear_alias]
        mu = gear.get("parameters", {}).get("mu")
        if mu is None:
            mu = _parameter_start(gear.get("fmu", ""), "mu")
        return {"supply": Path(self.template).stem, "speed_Hz": round(speed, 6),
                **({} if mu is None else {"friction_mu": float(mu)})}

    def scenario(self, **kwargs) -> Scenario:
        """The :class:`cemg.cosim.scenario.Scenario` of this case (relative paths from the template's folder),
        built from :meth:`scenario_doc` with no round trip through TOML; its ``text`` (what the results
        metadata records) is the document written once."""
        import tomli_w

        template = shipped_scenario(self.template)
        doc = self.scenario_doc(**kwargs)
        try:
            return scenario_from_doc(doc, text=tomli_w.dumps(doc), source=f"{self.name}.toml", base_dir=template.parent)
        except ScenarioError as exc:
            raise CaseError(f"case {self.name}: {exc}") from None

    def table_path(self) -> Path:
        """The file of :meth:`stiffness_table` (resolved like the FMU does)."""
        try:
            path = resolve_table(self.table if self.table is not None else self.stiffness_table())
        except TableNotFoundError as exc:
            raise CaseError(f"case {self.name}: {exc}") from None
        if self.table is not None:
            level = read_table(path).header.get("crack_level_percent")
            if level is None or abs(float(level) - self.crack_percent) > 1e-9:
                raise CaseError(f"case {self.name}: table {path} is for a {level} % crack, not "
                                f"crack_percent = {self.crack_percent:g} %")
        return path


def _parameter_start(fmu: str, variable: str) -> float | None:
    """The start value of a shipped FMU's parameter (its model description), or None where the FMU or the
    variable is not shipped (a user's FMU, or a path: the label is then left out)."""
    from cemg.fmus.builder import ensure_fmu, is_project_fmu

    if not is_project_fmu(fmu):   # a user's FMU or a path: no shipped default to state
        return None
    path = ensure_fmu(fmu)        # built once into the cache, as the run will use it
    st = path.stat()
    return _start_in(str(path), st.st_mtime_ns, variable)


@lru_cache(maxsize=32)
def _start_in(path: str, mtime_ns: int, variable: str) -> float | None:
    """The start value of ``variable`` in the FMU at ``path`` (read once per file version)."""
    from fmpy import read_model_description

    for v in read_model_description(path).modelVariables:
        if v.name == variable and v.start is not None:
            return float(v.start)
    return None


def _stiffness_code_hash() -> str:
    """Hash of the stiffness model's code and coefficient files: a generated table is recomputed whenever
    they change, so the cache never hands back a table of an older model."""
    from cemg import stiffness

    root = Path(stiffness.__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(root.glob("*.py")) + sorted((root / "resources").glob("*.txt")):
        h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:16]
