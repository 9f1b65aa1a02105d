"""The co-simulation's discrete-time linear model at an operating point, identified from the FMUs themselves.

Method (docs/linearised_model.md):

1. The scenario's FMUs are started and stepped by the master's rule (fixed step ``h``, Gauss-Seidel in
   ``order`` or Jacobi, inputs held over the step) to the end of the settling time: the operating point.
   The inputs are held as received ("zoh") whatever the scenario's ``coupling``: the model is that of the
   zoh co-simulation, which differs from the default extrapolating run by the coupling error of
   ``docs/coupling.md`` (0.13 % of y_p's and 2.2 % of T_e's fluctuation at 10 us on the default scenario).
   The steady state of this drive is a periodic orbit (50 Hz supply in abc coordinates, mesh stiffness
   turning with the pinion), not an equilibrium, so "the linear model" is the linearisation along that orbit.
2. Each FMU's state is saved there (``fmi2GetFMUstate``). FMI 2.0 co-simulation gives no access to the
   states themselves, and these FMUs declare ``providesDirectionalDerivative = false`` (their
   ``fmi2GetDirectionalDerivative`` answers fmi2Error), so the Jacobian of the one-step map cannot be read
   or perturbed state by state. What can be perturbed is every input the master sets: a connected
   (exchanged) input or a constant one (an excitation such as a load torque).
3. The stepped system's **impulse response** (its Markov parameters) to an input is a central finite
   difference of two stepped runs from the saved state: the input raised by ``+delta`` during the first
   communication step only, then by ``-delta``; ``(y+ - y-) / (2 delta)``, recorded after every step. The
   difference cancels the periodic orbit itself (supply, mesh harmonics, a crack's lines) exactly, and its
   error is O(delta^2) (central difference, e.g. Nocedal & Wright, *Numerical Optimization*, 2nd ed.,
   section 8.1). The state is restored before each run (``fmi2SetFMUstate``).
4. From the Markov parameters: the frequency response at any frequency, ``G(w) = sum_k g[k] exp(-j w (k+1) h)``
   (the discrete-time transfer of a zero-order-held input, exact for the stepped system), and a
   state-space realisation by the Eigensystem Realization Algorithm (Juang & Pappa, J. Guidance 8(5), 1985:
   SVD of the block Hankel matrix of the Markov parameters), whose eigenvalues are the modes.

Along a periodic orbit the linear model is time-periodic; :func:`impulse_response` can average the response
over pulse instants spread over one period of the fast periodicity (the mesh), which gives the
time-invariant part (the central harmonic transfer function, Wereley & Hall 1990; Pintelon & Schoukens,
*System Identification: A Frequency Domain Approach*, 2nd ed., ch. 2, for the FRF view).

Only Real connections and inputs are perturbed; a scenario with an ``[inputs]`` table is refused (its
inputs vary along the orbit; give them as constants or an FMU). The stepping is a Python loop over the
FMUs' raw ``fmi2DoStep`` / ``fmi2GetReal`` / ``fmi2SetReal`` (:class:`cemg.cosim.unit.FMUUnit`):
the compiled loop of the master has no state save and restore, and the master's stepping internals are
not its public interface.
"""
from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cemg.cosim import vartypes
from cemg.cosim.unit import FMUUnit, resolve_fmu
from cemg.cosim.scenario import Scenario, ScenarioError, load_scenario, resolve_file_parameters, validate
from cemg.errors import CemgError


class LinearisationError(CemgError, RuntimeError):
    """An FMU failed while the linear model was identified, or the scenario cannot be linearised."""


_REAL = vartypes.FMI2["Real"]


@dataclass(frozen=True)
class Mode:
    """One mode of a discrete-time linear model: natural frequency ``f_n_hz`` (Hz), damping ratio ``zeta``
    (1), and the continuous-time eigenvalue ``s`` (1/s) that the discrete one ``exp(s h)`` stands for."""
    f_n_hz: float
    zeta: float
    s: complex


def _read(u: FMUUnit, vrs: np.ndarray, buf: np.ndarray, t: float) -> np.ndarray:
    """``fmi2GetReal`` of ``vrs`` into ``buf`` (returned)."""
    if u.accessor("Get", _REAL)[0](u.component, vrs.ctypes.data, len(vrs), buf.ctypes.data) > 1:
        raise LinearisationError(f"FMU '{u.alias}' ({u.path.name}): fmi2GetReal failed at t = {t:.9g} s: "
                                 f"{u.last_messages()}")
    return buf


def _write(u: FMUUnit, vrs: np.ndarray, values: np.ndarray, t: float) -> None:
    """``fmi2SetReal`` of ``vrs`` to ``values`` (float64, contiguous)."""
    if u.accessor("Set", _REAL)[0](u.component, vrs.ctypes.data, len(vrs), values.ctypes.data) > 1:
        raise LinearisationError(f"FMU '{u.alias}' ({u.path.name}): fmi2SetReal failed at t = {t:.9g} s: "
                                 f"{u.last_messages()}")


class _Link:
    """The connections from one FMU's outputs to one FMU's inputs: one get, the affine unit map, one set,
    with every address taken once."""

    def __init__(self, source: FMUUnit, s_vr, target: FMUUnit, t_vr, factor, offset):
        self.source, self.target, self.factor, self.offset = source, target, factor, offset
        self.identity = bool(np.all(factor == 1.0) and np.all(offset == 0.0))
        self.buf = np.zeros(len(s_vr))
        self.n = len(s_vr)
        self._keep = (s_vr, t_vr)
        self.get = source.accessor("Get", _REAL)[0]
        self.set = target.accessor("Set", _REAL)[0]
        self.s_args = (source.component, s_vr.ctypes.data, self.n, self.buf.ctypes.data)
        self.t_args = (target.component, t_vr.ctypes.data, self.n, self.buf.ctypes.data)

    def read(self, t: float) -> None:
        if self.get(*self.s_args) > 1:
            raise LinearisationError(f"FMU '{self.source.alias}' ({self.source.path.name}): fmi2GetReal failed "
                                     f"at t = {t:.9g} s: {self.source.last_messages()}")
        if not self.identity:
            np.multiply(self.buf, self.factor, out=self.buf)
            np.add(self.buf, self.offset, out=self.buf)

    def write(self, t: float) -> None:
        if self.set(*self.t_args) > 1:
            raise LinearisationError(f"FMU '{self.target.alias}' ({self.target.path.name}): fmi2SetReal failed "
                                     f"at t = {t:.9g} s: {self.target.last_messages()}")

    def move(self, t: float) -> None:
        self.read(t)
        self.write(t)


class SteppedSystem:
    """The FMUs of a scenario, initialised and stepped as the master steps them, with their states saved and
    restored. ``close()`` (or ``with``) frees them."""

    def __init__(self, scenario: Scenario | str | Path):
        from fmpy import read_model_description

        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if sc.input_file is not None:
            raise sc.err("inputs", "a scenario with an [inputs] table cannot be linearised here: give the inputs "
                                   "as constants ([fmus.<alias>.inputs]) or from an FMU")
        self.sc, self.h, self.t0 = sc, sc.step_s, sc.start_time_s
        paths = {a: resolve_fmu(sc, a) for a in sc.fmus}
        md = {a: read_model_description(str(p)) for a, p in paths.items()}
        conversions = validate(sc, md)
        resolve_file_parameters(sc, md)
        for a, d in md.items():
            if d.fmiVersion != "2.0":
                raise sc.err(f"fmus.{a}.fmu", f"is an FMI {d.fmiVersion} FMU: the linearisation steps FMI 2.0 "
                                              f"co-simulation FMUs only (fmi2GetFMUstate / fmi2SetFMUstate)")
        self.units: dict[str, FMUUnit] = {}
        self._plans: dict = {}
        self._workdir = Path(tempfile.mkdtemp(prefix="cemg_linearise_"))
        try:
            for alias in sc.order:
                self.units[alias] = FMUUnit(alias, paths[alias], md[alias], self._workdir)
            for u in self.units.values():
                u.initialize(sc.fmus[u.alias].start_values(), self.t0)
            # per source FMU, its Real connections as one get into a buffer and one set per target, each with
            # the unit conversion factor * x + offset (cemg.cosim.units); addresses taken once (a step allocates
            # nothing)
            self._links = {a: [] for a in sc.order}
            for s_alias in sc.order:
                conns = [(t.split(".", 1), s.split(".", 1)[1]) for t, s in sc.connections if s.split(".")[0] == s_alias]
                for (t_alias, t_name), s_name in conns:
                    for alias, name in ((s_alias, s_name), (t_alias, t_name)):
                        if self.units[alias].vars[name].type != "Real":
                            raise sc.err("connections", f"{alias}.{name} is not Real: only Real connections can be "
                                                        f"linearised")
                for t_alias in sc.order:
                    block = [(t_name, s_name) for (ta, t_name), s_name in conns if ta == t_alias]
                    if not block:
                        continue
                    su, tu = self.units[s_alias], self.units[t_alias]
                    maps = [conversions.get(f"{t_alias}.{t}") for t, _ in block]
                    link = _Link(su, np.array([su.vr(n) for _, n in block], np.uint32), tu,
                                 np.array([tu.vr(t) for t, _ in block], np.uint32),
                                 np.array([1.0 if m is None else m.factor for m in maps]),
                                 np.array([0.0 if m is None else m.offset for m in maps]))
                    self._links[s_alias].append(link)
            self._steps = [(a, u, u.doStep, u.component, self._links[a]) for a, u in self.units.items()]
            self.n = 0  # communication points made: the FMUs stand at t0 + n h
            self._exchange_all()
        except BaseException:
            self.close()
            raise

    # ---- raw calls
    def get(self, alias: str, name: str) -> float:
        """The value of a Real variable ``name`` of FMU ``alias`` now."""
        u = self.units[alias]
        return float(_read(u, np.array([u.vr(name)], np.uint32), np.zeros(1), self.time_s)[0])

    def _exchange_all(self) -> None:
        links = [k for a in self.sc.order for k in self._links[a]]
        for k in links:
            k.read(self.time_s)
        for k in links:
            k.write(self.time_s)

    @property
    def time_s(self) -> float:
        """The communication point the FMUs stand at (s)."""
        return self.t0 + self.n * self.h

    # ---- stepping
    def step(self, kick: dict | None = None) -> None:
        """One communication step; ``kick``: {(alias, input): delta} added to those inputs during this step
        only (the value they held before comes back after it)."""
        t, h = self.t0 + self.n * self.h, self.h
        jacobi = self.sc.algorithm == "jacobi"
        for alias, u, do_step, comp, links in self._steps:
            held = []
            for (a, name), d in (kick or {}).items():
                if a == alias:
                    vr = np.array([u.vr(name)], np.uint32)
                    base = _read(u, vr, np.zeros(1), t).copy()
                    _write(u, vr, base + d, t)
                    held.append((vr, base))
            s = do_step(comp, t, h, 1)
            if s > 1:
                raise LinearisationError(f"FMU '{alias}' ({u.path.name}) returned status {s} from fmi2DoStep at "
                                         f"t = {t:.9g} s: {u.last_messages()}")
            for vr, base in held:
                _write(u, vr, base, t)
            if not jacobi:
                for link in links:
                    link.move(t + h)
        if jacobi:
            self._exchange_all()
        self.n += 1

    def _columns(self, record: list[str]) -> dict:
        """alias -> (indices into ``record``, value references) of the recorded variables of each FMU."""
        by_unit = {a: ([], []) for a in self.units}
        for i, q in enumerate(record):
            alias, name = q.split(".", 1) if "." in q else (q, "")
            if alias not in self.units or name not in self.units[alias].vars:
                raise ScenarioError(f"{self.sc.source}: linearise: no variable {q!r} (allowed: alias.variable of "
                                    f"the FMUs {list(self.units)})")
            by_unit[alias][0].append(i)
            by_unit[alias][1].append(self.units[alias].vr(name))
        return by_unit

    def _plan(self, record: tuple):
        """The master's compiled loop (:class:`cemg.cosim.stepper.CompiledPlan`) over these FMUs: per FMU one
        get of its connection sources and recorded variables into a row, then its connections set from the
        row; returns (plan, row width, column of each recorded variable)."""
        if record in self._plans:
            return self._plans[record]
        from cemg.cosim.stepper import CompiledPlan

        by_unit = self._columns(list(record))
        index = {a: i for i, a in enumerate(self.units)}
        code = _REAL.code
        units, where, col = [], np.zeros(len(record), int), 0
        for alias, u in self.units.items():
            get_fn = u.accessor("Get", _REAL)[1]
            vrs, links = [], []
            for k in self._links[alias]:
                identity = k.identity
                links.append((index[k.target.alias], k.target.accessor("Set", _REAL)[1], code, k._keep[1], k.n,
                              8 * (col + len(vrs)), None if identity else k.factor, None if identity else k.offset,
                              None if identity else np.zeros(k.n), None, None, None))   # zero-order hold
                vrs += list(k._keep[0])
            idx, rec_vrs = by_unit[alias]
            where[idx] = col + len(vrs) + np.arange(len(idx))
            vrs += rec_vrs
            gets = [(get_fn, code, np.array(vrs, np.uint32), len(vrs), 8 * col, None)] if vrs else []
            units.append((u.component, u.c_doStep, False, None, None, gets, [], links))
            col += len(vrs)
        self._plans[record] = (CompiledPlan(units), max(col, 1), where)
        return self._plans[record]

    def run(self, n_steps: int, record: list[str], kick: dict | None = None) -> np.ndarray:
        """``n_steps`` steps (the first with ``kick``); the (n_steps, len(record)) values of ``record``
        (qualified names ``alias.variable``) after each step. The steps after the first go through the
        master's compiled loop, which makes the same calls as :meth:`step`."""
        by_unit = self._columns(record)
        out = np.empty((n_steps, len(record)))
        if n_steps <= 0:
            return out
        self.step(kick)
        for alias, (idx, vrs) in by_unit.items():
            if idx:
                out[0, idx] = _read(self.units[alias], np.array(vrs, np.uint32), np.zeros(len(vrs)), self.time_s)
        if n_steps > 1:
            rows = self._steps_compiled(n_steps - 1, tuple(record), stride=True)
            out[1:] = rows
        return out

    def _steps_compiled(self, n: int, record: tuple, stride: bool):
        plan, width, where = self._plan(record)
        buf = np.zeros((n if stride else 1, width))
        failure, reached = plan.run(self.sc.algorithm == "jacobi", self.t0, self.h, self.n, self.n + n,
                                    buf.ctypes.data, 8 * width if stride else 0, 0, 0)
        if failure is not None:
            u = list(self.units.values())[failure.unit]
            self.n = reached
            raise LinearisationError(f"FMU '{u.alias}' ({u.path.name}) returned status {failure.status} at "
                                     f"t = {self.t0 + failure.step * self.h:.9g} s (step {failure.step}): "
                                     f"{u.last_messages()}")
        self.n += n
        return buf[:, where] if stride else None

    def settle(self) -> None:
        """Steps to the end of the scenario's settling time, ``t0 + settle_time_s`` (the operating point)."""
        n = self.sc.n_settle - self.n
        if n > 0:
            self._steps_compiled(n, (), stride=False)

    def save(self) -> tuple:
        """Every FMU's state and the step count (``fmi2GetFMUstate``)."""
        return self.n, {a: u.call("fmi2GetFMUstate", u.slave.getFMUstate) for a, u in self.units.items()}

    def restore(self, saved: tuple) -> None:
        self.n, states = saved
        for a, u in self.units.items():
            u.call("fmi2SetFMUstate", u.slave.setFMUstate, states[a])

    def free_state(self, saved: tuple) -> None:
        for a, u in self.units.items():
            u.call("fmi2FreeFMUstate", u.slave.freeFMUstate, saved[1][a])

    def close(self) -> None:
        for u in self.units.values():
            u.free()
        self.units = {}
        shutil.rmtree(self._workdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


@dataclass
class ImpulseResponse:
    """Markov parameters of the stepped system at an operating point.

    ``g[k, i]`` (unit of output i per unit of the input): change of output ``outputs[i]`` after step k + 1 per
    unit of ``input`` held during the first step only; ``nominal[k, i]``: the outputs on the orbit itself
    (the mean of the two runs: O(delta^2)); ``time_s[k]`` (s): the time of sample k; ``t_kick_s`` (s): when
    the kicked step began (per pulse instant when averaged, the first); ``h`` (s): the step."""
    input: str
    outputs: list
    g: np.ndarray
    nominal: np.ndarray
    time_s: np.ndarray
    t_kick_s: np.ndarray
    h: float

    def column(self, name: str) -> int:
        return self.outputs.index(name)

    def frequency_response(self, f_hz, name: str, g: np.ndarray | None = None) -> np.ndarray:
        """``G(f) = sum_k g[k] exp(-j 2 pi f (k + 1) h)`` of output ``name`` (or of the given sequence ``g``):
        the response to the held input ``Re(U exp(j 2 pi f t))`` is ``Re(U G(f) exp(j 2 pi f t))``."""
        seq = self.g[:, self.column(name)] if g is None else g
        f = np.atleast_1d(np.asarray(f_hz, float))
        lag = (np.arange(len(seq)) + 1) * self.h
        return np.exp(-2j * np.pi * f[:, None] * lag[None, :]) @ seq


def impulse_response(system: SteppedSystem, input_name: str, outputs: list, duration_s: float,
                     delta: float, instants: int = 1, spacing_s: float = 0.0) -> ImpulseResponse:
    """The Markov parameters of ``outputs`` to ``input_name`` (``alias.input``) over ``duration_s`` (s) from
    the system's current point, by central differences with the kick ``delta`` (the input's unit).

    ``instants`` > 1: the responses of kicks at the current point and at ``spacing_s`` (s) after each other
    are averaged (each after the steps that lead there), the time-invariant part of a periodic linearisation
    (module docstring). The system is left at the point it started from."""
    if not delta > 0:
        raise ValueError(f"impulse_response: delta = {delta!r}; allowed: a positive kick in the unit of {input_name}")
    alias, name = input_name.split(".", 1)
    if alias not in system.units or system.units[alias].vars.get(name) is None or \
            system.units[alias].vars[name].causality != "input":
        raise ScenarioError(f"{system.sc.source}: linearise: {input_name!r} is not an input of the scenario's FMUs "
                            f"(allowed: alias.input)")
    n = int(round(duration_s / system.h))
    if n < 2:
        raise ValueError(f"impulse_response: duration_s = {duration_s!r}; allowed: at least two steps of {system.h} s")
    gap = int(round(spacing_s / system.h))
    start = system.save()
    try:
        g = np.zeros((n, len(outputs)))
        nominal = np.zeros((n, len(outputs)))
        kicks = []
        for i in range(instants):
            system.restore(start)
            if i and gap:
                system.run(i * gap, [])
            point = system.save()
            kicks.append(system.time_s)
            runs = []
            for sign in (1.0, -1.0):
                system.restore(point)
                runs.append(system.run(n, outputs, {(alias, name): sign * delta}))
            system.free_state(point)
            g += (runs[0] - runs[1]) / (2 * delta)
            nominal += 0.5 * (runs[0] + runs[1])
        system.restore(start)
    finally:
        system.free_state(start)
    t_first = kicks[0]
    return ImpulseResponse(input_name, list(outputs), g / instants, nominal / instants,
                           t_first + (np.arange(n) + 1) * system.h, np.array(kicks), system.h)


def era(markov: np.ndarray, order: int, h: float, decimate: int = 1, skip: int = 0,
        rows: int | None = None) -> list[Mode]:
    """Modes of the discrete-time system whose Markov parameters (impulse response) are ``markov`` ((n,) or
    (n, outputs), the sample after each step ``h`` s), by the Eigensystem Realization Algorithm (Juang &
    Pappa 1985): the samples ``skip + k decimate`` form the block Hankel matrices H0 and H1 (shifted by one),
    ``H0 = U S V^T`` truncated to ``order``, ``A = S^-1/2 U^T H1 V S^-1/2``; each eigenvalue ``mu`` of ``A``
    stands for ``s = ln(mu) / (decimate h)``. Decimation keeps the Markov structure (the sequence of
    ``A^decimate``) and aliases modes above ``1 / (2 decimate h)``. Returns the modes with ``Im s >= 0``,
    lowest frequency first."""
    y = np.asarray(markov, float)
    y = y[:, None] if y.ndim == 1 else y
    y = y[skip::decimate]
    y = y / np.maximum(np.sqrt(np.mean(y ** 2, axis=0)), np.finfo(float).tiny)  # outputs on equal terms
    n, p = y.shape
    r = rows or min((n - 1) // 2, 60)  # 60 block rows: the SVD stays small, enough for a low-order model
    c = n - 1 - r
    if order < 1 or order > min(r * p, c):
        raise ValueError(f"era: order = {order}; allowed: 1 to {min(r * p, c)} for {n} samples")
    h0 = np.vstack([y[i:i + c].T for i in range(r)])
    h1 = np.vstack([y[i + 1:i + 1 + c].T for i in range(r)])
    u, s, vt = np.linalg.svd(h0, full_matrices=False)
    u, s, vt = u[:, :order], s[:order], vt[:order]
    w = 1 / np.sqrt(s)
    a = (w[:, None] * u.T) @ h1 @ (vt.T * w[None, :])
    modes = []
    for mu in np.linalg.eigvals(a):
        sc = np.log(complex(mu)) / (decimate * h)
        if sc.imag < 0:
            continue
        modes.append(Mode(abs(sc) / (2 * np.pi), -sc.real / abs(sc), sc))
    return sorted(modes, key=lambda m: m.f_n_hz)
