"""A motor FMU as a pythonfmu user writes it (FMI 2.0): its own names (input ``omega``, output ``tau``),
no units (pythonfmu cannot declare one), a linear torque-speed characteristic of an induction motor near
synchronous speed (small slip: torque proportional to slip, e.g. Fitzgerald & Kingsley, *Electric
Machinery*, ch. 6): tau = k (w_sync - omega), omega in rad/s, tau in N.m."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PyMotor(Fmi2Slave):
    author = "CEMG tests"
    description = "Linear torque-speed characteristic near synchronous speed"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.omega = 0.0
        self.tau = 0.0
        self.w_sync = 157.07963267948966  # 4 poles at 50 Hz, rad/s
        self.k = 5.0                       # N.m per rad/s of slip
        self.register_variable(Real("omega", causality=Fmi2Causality.input))
        self.register_variable(Real("tau", causality=Fmi2Causality.output))
        self.register_variable(Real("w_sync", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        self.tau = self.k * (self.w_sync - self.omega)
        return True
