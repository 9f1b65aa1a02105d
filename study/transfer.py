"""The drive's small-signal physics from its linearised co-simulation (:mod:`cemg.cosim.linearise`): the
electromechanical mode, and the transfer from a load-torque excitation on the gear shaft to the motor speed,
the pinion vibration ``y_p`` and the stator-current sidebands ``f_s +- f``; each beside the time-domain
model it must reproduce (docs/linearised_model.md).

Current sidebands. With the stator current space vector (Park's complex vector, Krause, Wasynczuk & Sudhoff,
*Analysis of Electric Machinery and Drive Systems*, ch. 3) ``i_s = (2/3)(i_a + a i_b + a^2 i_c)``,
``a = exp(j 2 pi / 3)``, and its synchronous-frame value ``i_dq = i_s exp(-j w_s t)``, a balanced machine on a
balanced supply is time-invariant in ``i_dq`` (Krause ch. 6: the small-signal model in the synchronous frame).
A held input ``Re(U exp(j w t))`` then moves ``i_dq`` by ``(U G(w) e^{jwt} + U* G(-w) e^{-jwt}) / 2`` and the
phase current ``i_a = Re(i_s)`` (no zero sequence) carries lines at ``f_s + f`` of amplitude
``|U G(w)| / 2`` and at ``f_s - f`` of ``|U G(-w)| / 2``, against the fundamental ``|i_dq|``: dBc.

Paths. A path is switched off by a GearPairL parameter in a second linearisation (``mu = 0``: no sliding
friction; ``K_t`` x 100: a rigid motor-pinion shaft). A fault's own excitation (a crack's stiffness loss, or a
spall's, pitch error's, missing tooth's or runout's transmission error, docs/faults.md) is inside the GearPair
and no input reaches it: :func:`crack_lines` reads its sidebands from a time-domain run and turns each into the
gear-shaft torque line the linear model says gives it, with the friction on and off. A fault repeats once per
revolution of the body that carries it: the pinion (tooth 0's faults, the pinion's runout) at ``f_p``, the gear
(its runout) at ``f_g = f_p Z_p / Z_g``; a case with faults on both reads the pinion's line.
"""
from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.linearise import ImpulseResponse, Mode, SteppedSystem, era, impulse_response
from cemg.cosim.scenario import Scenario, scenario_from_doc
from cemg.study.case import Case, shipped_scenario
from cemg.study.channels import alias_of, shipped_channels

# the gear pair and the motor are the FMUs of the shipped scenarios' angle and current channels; the load is
# the Brake FMU of a shipped scenario, copied with its connections (no alias is spelled here)
GEAR = alias_of(shipped_channels().angle)
MOTOR = alias_of(shipped_channels().current)
LOAD_INPUT = f"{GEAR}.T_L"
RECORD = [f"{GEAR}.w_m", f"{GEAR}.y_p", f"{MOTOR}.T_e", f"{MOTOR}.i_as", f"{MOTOR}.i_bs", f"{MOTOR}.i_cs"]
KICK_FRACTION = 0.1        # the kick of one step on T_L, relative to the load: linear to O(kick^2) (central)
IMPULSE_S = 0.3            # s of impulse response: the 27.9 Hz mode (zeta 0.11) decays to 3e-3 in it
ERA_DECIMATE, ERA_SKIP, ERA_ORDER = 200, 200, 4  # 500 Hz samples from 2 ms on, 4 states: the two slow modes
A = np.exp(2j * np.pi / 3)


def _doc(case: Case, settle_time_s: float, duration_s: float, gear: dict | None) -> dict:
    doc = case.scenario_doc(settle_time_s=settle_time_s, duration_s=duration_s)
    spec = doc["fmus"][GEAR]
    spec["fmu"] = "GearPairL"      # the GearPair with T_L as an input (docs/architecture.md)
    torque = spec["parameters"].pop("T_L")
    spec["parameters"].update(gear or {})
    doc["log"] = {"variables": list(RECORD)}
    doc.pop("labels", None)
    return doc, torque


def _scenario(doc: dict) -> Scenario:
    import tomli_w

    return scenario_from_doc(doc, text=tomli_w.dumps(doc), source="transfer.toml",
                             base_dir=shipped_scenario("default").parent)


def linear_scenario(case: Case, *, settle_time_s: float = 1.0, gear: dict | None = None) -> Scenario:
    """The case's drive with the gear-shaft load ``T_L`` (N.m) a constant input of the GearPairL, the point to
    linearise at; ``gear``: parameters of the GearPairL that replace the case's (e.g. ``{"mu": 0.0}``)."""
    doc, torque = _doc(case, settle_time_s, 1e-3, gear)  # the duration is not stepped
    doc["fmus"][GEAR]["inputs"] = {"T_L": torque}
    return _scenario(doc)


def ripple_scenario(case: Case, ripple: float, f_hz: float, *, settle_time_s: float = 1.0,
                    duration_s: float = 2.0, gear: dict | None = None) -> Scenario:
    """The same drive in the time domain with the load from the Brake FMU: ``T_0 (1 + ripple sin(2 pi f t))``."""
    doc, torque = _doc(case, settle_time_s, duration_s, gear)
    load, section, connections = _shipped_load()
    doc["simulation"]["order"] = [GEAR, load, MOTOR]
    doc["fmus"][load] = {**section, "parameters": {"T_0": torque, "a": float(ripple), "f": float(f_hz),
                                                   "phi": 0.0, "T_fan": 0.0}}
    doc["connections"].update(connections)
    return _scenario(doc)


def _shipped_load() -> tuple[str, dict, dict]:
    """The Brake FMU of the first shipped scenario that has one (the ``brake`` scenario): its alias, its
    ``[fmus.<alias>]`` section and the connections into and out of it."""
    import tomllib

    docs = (tomllib.loads(f.read_text()) for f in sorted(shipped_scenario("default").parent.glob("*.toml")))
    doc = next(d for d in docs if any(f.get("fmu") == "Brake" for f in d.get("fmus", {}).values()))
    load = next(a for a, f in doc["fmus"].items() if f.get("fmu") == "Brake")
    connections = {t: s for t, s in doc["connections"].items() if alias_of(t) == load or alias_of(s) == load}
    return load, {k: v for k, v in doc["fmus"][load].items() if k != "parameters"}, connections


def space_vector(ia, ib, ic) -> np.ndarray:
    """``(2/3)(i_a + a i_b + a^2 i_c)`` (A): amplitude of the positive sequence (module docstring)."""
    return (2.0 / 3.0) * (np.asarray(ia) + A * np.asarray(ib) + A * A * np.asarray(ic))


@dataclass(frozen=True)
class Transfer:
    """The response of the drive to a load-torque line of amplitude ``amplitude_Nm`` (N.m) at ``f_hz`` (Hz) on
    the gear shaft: the lines of ``w_m`` (rad/s) and ``y_p`` (m) at f, the current sidebands at
    ``f_s - f`` and ``f_s + f`` (dBc against the fundamental ``i_1_A``, A, amplitudes)."""
    f_hz: float
    amplitude_Nm: float
    w_m_rad_s: float
    y_p_m: float
    lower_dbc: float
    upper_dbc: float
    i_1_A: float


@dataclass
class LinearDrive:
    """The linearised drive of a case: its impulse response to T_L and the supply frequency ``f_s_hz``."""
    case: Case
    response: ImpulseResponse
    f_s_hz: float
    torque_Nm: float

    def transfer(self, f_hz: float, amplitude_Nm: float) -> Transfer:
        r = self.response
        g = {q: r.g[:, r.column(q)] for q in RECORD}
        nom = {q: r.nominal[:, r.column(q)] for q in RECORD}
        rot = np.exp(-2j * np.pi * self.f_s_hz * r.time_s)
        idq = space_vector(*(g[f"{MOTOR}.{p}"] for p in ("i_as", "i_bs", "i_cs"))) * rot
        i_1 = float(np.abs(np.mean(space_vector(*(nom[f"{MOTOR}.{p}"] for p in ("i_as", "i_bs", "i_cs"))) * rot)))
        up, low = (abs(r.frequency_response(sign * f_hz, "", idq)[0]) * amplitude_Nm / 2 for sign in (1, -1))
        return Transfer(f_hz, amplitude_Nm, float(abs(r.frequency_response(f_hz, f"{GEAR}.w_m")[0]) * amplitude_Nm),
                        float(abs(r.frequency_response(f_hz, f"{GEAR}.y_p")[0]) * amplitude_Nm),
                        _db(low / i_1), _db(up / i_1), i_1)

    def amplification_db(self, f_hz: float) -> float:
        """The dynamic amplification of the current sidebands at ``f_hz`` over their quasi-static value
        (dB): the mean of the two sidebands' ``|G(+-f)|`` against ``|G(0)|``, the torque-slip path alone."""
        static = self.transfer(1e-9, 1.0)
        at = self.transfer(f_hz, 1.0)
        mean = lambda tr: 0.5 * (10 ** (tr.lower_dbc / 20) + 10 ** (tr.upper_dbc / 20))  # noqa: E731
        return _db(mean(at) / mean(static))

    def modes(self) -> list[Mode]:
        """The modes of the speed and torque response (ERA, :func:`cemg.cosim.linearise.era`)."""
        r = self.response
        cols = [r.column(f"{GEAR}.w_m"), r.column(f"{MOTOR}.T_e")]
        return era(r.g[:, cols], ERA_ORDER, r.h, decimate=ERA_DECIMATE, skip=ERA_SKIP)

    def electromechanical_mode(self) -> Mode:
        """The least damped mode below 100 Hz: the rotor speed against the machine's torque-slip stiffness."""
        return min((m for m in self.modes() if m.f_n_hz < 100.0), key=lambda m: m.zeta)


def _db(x: float) -> float:
    return 20.0 * math.log10(x) if x > 0 else -math.inf


def linearise(case: Case, *, gear: dict | None = None, settle_time_s: float = 1.0,
              duration_s: float = IMPULSE_S) -> LinearDrive:
    """Settle the case's drive (``gear``: GearPairL parameters replacing the case's), then its impulse
    response to the gear-shaft load (module docstring)."""
    sc = linear_scenario(case, settle_time_s=settle_time_s, gear=gear)
    torque = float(sc.fmus[GEAR].inputs["T_L"])
    f_s = float(sc.fmus[MOTOR].parameters.get("f_s", 50.0))
    with SteppedSystem(sc) as system:
        system.settle()
        response = impulse_response(system, LOAD_INPUT, RECORD, duration_s, KICK_FRACTION * torque)
    return LinearDrive(case, response, f_s, torque)


def line(x: np.ndarray, t: np.ndarray, f_hz: float) -> complex:
    """Complex amplitude of the line at ``f_hz`` in ``x(t)`` (``x = Re(X exp(j 2 pi f t))``): the record
    should hold whole periods of it."""
    return complex(2.0 * np.mean(np.asarray(x) * np.exp(-2j * np.pi * f_hz * np.asarray(t))))


def time_domain_transfer(case: Case, ripple: float, f_hz: float, *, gear: dict | None = None,
                         duration_s: float = 2.0) -> Transfer:
    """The same lines from two time-domain runs of the master (Brake ripple ``ripple`` at ``f_hz`` and a
    constant brake), read from their difference over whole periods of f and f_s, so that the orbit's own
    lines (mesh, the pinion's rotation) cancel."""
    runs = [run_scenario(ripple_scenario(case, a, f_hz, duration_s=duration_s, gear=gear), progress=False,
                         write=False) for a in (ripple, 0.0)]
    t = runs[0]["time"].to_numpy()
    d = {q: runs[0][q].to_numpy() - runs[1][q].to_numpy() for q in RECORD}
    f_s = float(runs[0].attrs["metadata"]["fmus"][MOTOR]["parameter_values"].get("f_s", 50.0))
    i_1 = abs(line(runs[1][f"{MOTOR}.i_as"].to_numpy(), t, f_s))
    torque = float(runs[0].attrs["metadata"]["fmus"][_shipped_load()[0]]["parameters"]["T_0"])
    return Transfer(f_hz, ripple * torque, abs(line(d[f"{GEAR}.w_m"], t, f_hz)), abs(line(d[f"{GEAR}.y_p"], t, f_hz)),
                    _db(abs(line(d[f"{MOTOR}.i_as"], t, f_s - f_hz)) / i_1),
                    _db(abs(line(d[f"{MOTOR}.i_as"], t, f_s + f_hz)) / i_1), i_1)


def ring_down(case: Case, step: float = 0.05, *, window_s: float = 0.3, settle_time_s: float = 1.0,
              skip_s: float = 2e-3) -> Mode:
    """The electromechanical mode of the time-domain model: the load steps by ``step`` (relative) at the end
    of settling (an ``[inputs]`` table), and ``w_m`` over ``window_s`` after it is fitted by least squares
    (scipy) with ``c + exp(-sigma t)(a cos(w_d t) + b sin(w_d t)) + d exp(-beta t)``:
    ``f_n = sqrt(w_d^2 + sigma^2) / (2 pi)``, ``zeta = sigma / (2 pi f_n)``."""
    import pandas as pd
    from scipy.optimize import curve_fit

    doc, torque = _doc(case, settle_time_s, window_s, None)
    with tempfile.TemporaryDirectory(prefix="cemg_ringdown_") as tmp:
        table = Path(tmp) / "load_step.csv"
        t_step = settle_time_s
        pd.DataFrame({"time": [0.0, t_step, t_step, t_step + window_s + 1.0],
                      f"{GEAR}.T_L": [torque, torque, torque * (1 + step), torque * (1 + step)]}).to_csv(table, index=False)
        doc["inputs"] = {"file": str(table), "interpolation": "hold"}
        doc["log"] = {"variables": [f"{GEAR}.w_m"]}
        df = run_scenario(_scenario(doc), progress=False, write=False)
    t = df["time"].to_numpy() - t_step
    w = df[f"{GEAR}.w_m"].to_numpy()
    keep = t > skip_s  # default 2 ms: the shaft and mesh transients of the step are over (modes above 100 Hz)
    t, w = t[keep], w[keep]

    def model(t, c, a, b, sigma, wd, d, beta):
        return c + np.exp(-sigma * t) * (a * np.cos(wd * t) + b * np.sin(wd * t)) + d * np.exp(-beta * t)
    # first guess from the record alone: the final value, the swing, a damped 25 Hz oscillation
    p0 = [w[-1], w[0] - w[-1], 0.0, 20.0, 2 * np.pi * 25.0, 0.0, 50.0]
    p, _ = curve_fit(model, t, w, p0=p0, maxfev=20000)
    sigma, wd = abs(p[3]), abs(p[4])
    wn = math.hypot(sigma, wd)
    return Mode(wn / (2 * np.pi), sigma / wn, complex(-sigma, wd))


PATHS = {"full model": None, "no sliding friction (mu = 0)": {"mu": 0.0},
         "rigid motor-pinion shaft (K_t x 100)": {"K_t": 1.0e6}}


@dataclass(frozen=True)
class PathRow:
    """One row of the decomposition: the current sideband at ``f_s - f`` and ``f_s + f`` (dBc) of a load line
    with a path switched off (``gear``: the GearPairL parameters that switch it off), and the path's share
    of the full model's sideband amplitude (%, their mean): ``100 (1 - |G_off| / |G_full|)``, negative where the
    path lowers the sideband."""
    path: str
    gear: dict | None
    lower_dbc: float
    upper_dbc: float
    share_percent: float


def decomposition(case: Case, f_hz: float = 25.0, ripple: float = 0.01, paths: dict = PATHS) -> tuple:
    """The linearised paths of a load-torque line of ``ripple`` times the case's load at ``f_hz`` (Hz):
    (the full model's :class:`LinearDrive`, its :class:`Transfer`, [:class:`PathRow`])."""
    rows, full, drive = [], None, None
    for name, gear in paths.items():
        lin = linearise(case, gear=gear)
        tr = lin.transfer(f_hz, ripple * lin.torque_Nm)
        amp = 0.5 * (10 ** (tr.lower_dbc / 20) + 10 ** (tr.upper_dbc / 20))
        if full is None:
            drive, full, full_amp = lin, tr, amp
        rows.append(PathRow(name, gear, tr.lower_dbc, tr.upper_dbc, 100.0 * (1.0 - amp / full_amp)))
    return drive, full, rows


@dataclass(frozen=True)
class CrackLines:
    """A fault's current sidebands at ``f_s -+ f`` (dBc) in a time-domain run, ``f_p_hz`` (Hz) the pinion's
    mean rotation frequency, and the torque line on the gear shaft (N.m) that the linear model says would give
    each of them (``equivalent_lower_Nm``, ``equivalent_upper_Nm``): equal when the fault acts on the motor as
    one torque line through the drivetrain. ``f_hz`` (Hz): the fault's line, ``f_p`` (a pinion fault) or
    ``f_g`` (the gear's runout)."""
    f_p_hz: float
    lower_dbc: float
    upper_dbc: float
    equivalent_lower_Nm: float
    equivalent_upper_Nm: float
    f_hz: float | None = None


#: the Case fields of the transmission-error faults (docs/faults.md), in the decomposition's words
TE_FAULTS = {"spall_depth_um": "spall", "pitch_error_um": "pitch error", "missing_tooth": "missing tooth",
             "broken_tooth": "broken tooth", "pinion_runout_um": "pinion runout", "gear_runout_um": "gear runout"}
BODIES = ("pinion", "gear")


def faults_of(case: Case) -> list[str]:
    """The faults a case holds, in words (``"crack"`` first, then TE_FAULTS); empty for a healthy case."""
    return (["crack"] if case.crack_percent > 0 else []) + [w for f, w in TE_FAULTS.items() if getattr(case, f)]


def fault_body(case: Case) -> str:
    """The body whose revolution the case's fault line follows (module docstring): ``"gear"`` for a gear
    runout alone, else ``"pinion"``."""
    return "gear" if faults_of(case) == ["gear runout"] else "pinion"


def _window_line(x: np.ndarray, t: np.ndarray, f_hz: float) -> complex:
    """Complex amplitude of a line at ``f_hz`` in the complex record ``x(t)`` (``x = X exp(j 2 pi f t)``),
    through a 4-term Blackman-Harris window (Harris, Proc. IEEE 66(1), 1978: sidelobes below -92 dB), so that
    f need not fall on a bin."""
    w = _blackman_harris(len(x))
    return complex(np.sum(w * x * np.exp(-2j * np.pi * f_hz * t)) / np.sum(w))


def _blackman_harris(n: int) -> np.ndarray:
    from scipy.signal.windows import blackmanharris

    return blackmanharris(n, sym=False)


def crack_lines(case: Case, lin: LinearDrive, *, gear: dict | None = None, duration_s: float = 2.0,
                body: str = "pinion") -> CrackLines:
    """The case's fault sidebands from a time-domain run (the case's own scenario, ``gear`` replacing
    GearPair parameters), read in the synchronous frame (module docstring) where the fundamental is the mean
    and is removed exactly, at ``f_s -+ f`` with ``f`` once per revolution of ``body`` (``"pinion"``: f_p;
    ``"gear"``: f_g = f_p Z_p / Z_g, the GearPair's tooth numbers), and each turned into its equivalent
    gear-shaft torque line by ``lin``."""
    if body not in BODIES:
        raise ValueError(f"crack_lines: body = {body!r}; allowed {list(BODIES)}")
    doc = case.scenario_doc(duration_s=duration_s, log=[f"{GEAR}.w_p"] + RECORD[3:])
    doc["fmus"][GEAR]["parameters"].update(gear or {})
    doc.pop("labels", None)
    df = run_scenario(_scenario(doc), progress=False, write=False)
    t = df["time"].to_numpy()
    f_p = float(np.mean(df[f"{GEAR}.w_p"].to_numpy())) / (2 * np.pi)
    f = f_p
    if body == "gear":   # the gear turns Z_p / Z_g as fast as the pinion
        values = df.attrs["metadata"]["fmus"][GEAR]["parameter_values"]
        f = f_p * int(values["Z_p"]) / int(values["Z_g"])
    idq = space_vector(*(df[f"{MOTOR}.{p}"].to_numpy() for p in ("i_as", "i_bs", "i_cs"))) * \
        np.exp(-2j * np.pi * lin.f_s_hz * t)
    i_1 = abs(np.mean(idq))
    up, low = (abs(_window_line(idq - np.mean(idq), t, sign * f)) for sign in (1, -1))
    unit = lin.transfer(f, 1.0)  # the sidebands of a 1 N.m line at f, dBc of the linear operating point
    per_nm_low, per_nm_up = (10 ** (db / 20) * unit.i_1_A for db in (unit.lower_dbc, unit.upper_dbc))
    return CrackLines(f_p, _db(low / i_1), _db(up / i_1), low / per_nm_low, up / per_nm_up, f)


def decomposition_table(cases: dict, f_hz: float = 25.0, ripple: float = 0.01) -> str:
    """Markdown for the map's report: per case (label -> Case), the electromechanical mode and its
    amplification, the paths of a load line of ``ripple`` at ``f_hz`` (:func:`decomposition`: path, dBc at
    f_s -+ f, share %), and for a case with a fault (a crack, or a transmission-error fault: :func:`faults_of`)
    its own sidebands at f_s -+ f_p (f_g for a gear runout, :func:`fault_body`; time domain) with the sliding
    friction on and off, each with the gear-shaft torque line that the linear model says gives it; the
    friction share is ``100 (1 - T_mu0 / T_full)`` of that torque. With mu = 0 what is left is the fault's
    stiffness change (a crack) or its stiffness change and transmission error (the other faults)."""
    out = ["| case | path | lower sideband (dBc) | upper sideband (dBc) | equivalent torque line (N.m) | share (%) |",
           "| --- | --- | --- | --- | --- | --- |"]
    notes = []
    for label, case in cases.items():
        drive, _, rows = decomposition(case, f_hz, ripple)
        m = drive.electromechanical_mode()
        out += [f"| {label} | load line {ripple:g} x T_L at {f_hz:g} Hz: {r.path} | {r.lower_dbc:.2f} | "
                f"{r.upper_dbc:.2f} | {ripple * drive.torque_Nm:.4g} | {r.share_percent:.1f} |" for r in rows]
        f_p = None
        kinds = faults_of(case)
        if kinds:
            kind, body = " + ".join(kinds), fault_body(case)
            full = crack_lines(case, drive, body=body)
            off = crack_lines(case, drive, gear={"mu": 0.0}, body=body)
            f_p = full.f_hz
            t_full = 0.5 * (full.equivalent_lower_Nm + full.equivalent_upper_Nm)
            t_off = 0.5 * (off.equivalent_lower_Nm + off.equivalent_upper_Nm)
            alone = "stiffness alone" if kinds == ["crack"] else "stiffness and transmission error alone"
            out.append(f"| {label} | {kind} at f_{body[0]} = {f_p:.3f} Hz: full model | {full.lower_dbc:.2f} | "
                       f"{full.upper_dbc:.2f} | {t_full:.4g} | 100.0 |")
            out.append(f"| {label} | {kind}: {alone} (mu = 0) | {off.lower_dbc:.2f} | {off.upper_dbc:.2f} | "
                       f"{t_off:.4g} | {100 * t_off / t_full:.1f} |")
            out.append(f"| {label} | {kind}: sliding friction (full - mu = 0) | | | | {100 * (1 - t_off / t_full):.1f} |")
        at = f_p or f_hz
        notes.append(f"{label}: electromechanical mode {m.f_n_hz:.2f} Hz, damping ratio {m.zeta:.3f}; at "
                     f"{at:.2f} Hz it raises the current sidebands of a torque line by {drive.amplification_db(at):.1f} dB "
                     f"over the quasi-static torque-slip path")
    return "\n".join(out + [""] + notes)
