"""The same motor as ``py_motor.py`` written with pythonfmu3: an FMI 3.0 co-simulation FMU (Float64
variables), tau = k (w_sync - omega) (small-slip induction motor, see py_motor.py). Above ``omega_max`` it
asks the master to terminate the simulation (FMI 3.0 ``fmi3DoStep`` ``terminateSimulation``)."""
from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64
from pythonfmu3.fmi3slave import Fmi3StepResult


class PyMotor3(Fmi3Slave):
    author = "CEMG tests"
    description = "Linear torque-speed characteristic near synchronous speed (FMI 3.0)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.omega = 0.0
        self.tau = 0.0
        self.w_sync = 157.07963267948966
        self.k = 5.0
        self.omega_max = 1e6  # rad/s
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous))
        self.register_variable(Float64("omega", causality=Fmi3Causality.input))
        self.register_variable(Float64("tau", causality=Fmi3Causality.output))
        self.register_variable(Float64("w_sync", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed))
        self.register_variable(Float64("k", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed))
        self.register_variable(Float64("omega_max", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed))
        self.time = 0.0

    def do_step(self, current_time, step_size):
        self.tau = self.k * (self.w_sync - self.omega)
        self.time = current_time + step_size
        return Fmi3StepResult(terminateSimulation=self.omega > self.omega_max)
