within CEMG;
model InductionMotor
  "Three-phase squirrel-cage induction motor in natural abc coordinates (3 stator + 3 rotor windings, rotor-angle-dependent inductances, torque from the co-energy); Krause, Analysis of Electric Machinery, ch. 6"

  parameter Real V_ll(unit="V", min=0, max=1e5) = 400 "Line-to-line RMS supply voltage";
  parameter Real f_s(unit="Hz", min=0, max=1e4) = 50 "Supply frequency";
  parameter Integer P(min=2, max=200) = 4 "Number of poles (even)";
  parameter Real R_s(unit="Ohm", min=0, max=1e6) = 1.405 "Stator phase resistance";
  parameter Real R_r(unit="Ohm", min=0, max=1e6) = 1.395 "Rotor phase resistance referred to the stator";
  parameter Real L_ls(unit="H", min=0, max=1e3) = 0.005839 "Stator leakage inductance (> 0)";
  parameter Real L_lr(unit="H", min=0, max=1e3) = 0.005839
    "Rotor leakage inductance referred to the stator (> 0)";
  parameter Real L_m(unit="H", min=0, max=1e3) = 0.1722
    "Per-phase magnetising inductance of the equivalent circuit; L_ms = (2/3) L_m (> 0)";
  parameter Integer n_substeps(min=1, max=1000000) = 1
    "Internal RK4 steps per communication step";

  input Real w_m(unit="rad/s", min=-1e5, max=1e5, start=0)
    "Mechanical rotor speed (held constant over a communication step)";

  output Real T_e(unit="N.m") "Electromagnetic torque on the rotor";
  output Real i_as(unit="A") "Stator current, phase a";
  output Real i_bs(unit="A") "Stator current, phase b";
  output Real i_cs(unit="A") "Stator current, phase c";
  output Real i_ar(unit="A") "Rotor current referred to the stator, phase a";
  output Real i_br(unit="A") "Rotor current referred to the stator, phase b";
  output Real i_cr(unit="A") "Rotor current referred to the stator, phase c";
  output Real theta_m(unit="rad", start=0, fixed=true) "Mechanical rotor angle integrated from w_m";
  output Real P_in(unit="W") "Instantaneous electrical input power v_s . i_s";
  output Real E_in(unit="J", start=0, fixed=true)
    "Electrical input energy since initialisation (integral of P_in)";
  output Real E_cu(unit="J", start=0, fixed=true) "Winding (copper) losses since initialisation";
  output Real E_mech(unit="J", start=0, fixed=true) "Mechanical work delivered, integral of T_e w_m";
  output Real W_mag(unit="J") "Magnetic field energy 1/2 i^T L i";

protected
  constant Real pi = 3.14159265358979323846;
  final parameter Real L_ms(unit="H") = 2/3*L_m "Stator-rotor mutual inductance amplitude, (2/3) L_m";
  final parameter Real M3[3, 3] = [1, -0.5, -0.5; -0.5, 1, -0.5; -0.5, -0.5, 1]
    "Pattern of the magnetising inductances within the stator and within the rotor";
  Real lambda[6](each unit="Wb", each start=0, each fixed=true)
    "Flux linkages: stator a, b, c, rotor a, b, c (the machine starts de-energised)";
  Real i[6](each unit="A") "Currents: stator a, b, c, rotor a, b, c";
  Real theta_e(unit="rad") "Electrical rotor angle (P/2) theta_m";
  Real v[3](each unit="V") "Stator phase voltages";
  Real C[3, 3] "cos(theta_e + phase) pattern of the stator-rotor mutual inductances";
  Real S[3, 3] "sin(theta_e + phase) pattern: d C / d theta_e = -S";
  Real L[6, 6](each unit="H") "Inductance matrix L(theta_e)";
  Real P_cu(unit="W") "Winding losses";

equation
  theta_e = 0.5*P*theta_m;
  C = [cos(theta_e), cos(theta_e + 2*pi/3), cos(theta_e - 2*pi/3);
       cos(theta_e - 2*pi/3), cos(theta_e), cos(theta_e + 2*pi/3);
       cos(theta_e + 2*pi/3), cos(theta_e - 2*pi/3), cos(theta_e)];
  S = [sin(theta_e), sin(theta_e + 2*pi/3), sin(theta_e - 2*pi/3);
       sin(theta_e - 2*pi/3), sin(theta_e), sin(theta_e + 2*pi/3);
       sin(theta_e + 2*pi/3), sin(theta_e - 2*pi/3), sin(theta_e)];
  L = [L_ls*identity(3) + L_ms*M3, L_ms*C;
       L_ms*transpose(C), L_lr*identity(3) + L_ms*M3];
  lambda = L*i "Flux linkages; solved for the currents (linear system, L symmetric positive definite)";

  v = sqrt(2/3)*V_ll*{cos(2*pi*f_s*time), cos(2*pi*f_s*time - 2*pi/3), cos(2*pi*f_s*time + 2*pi/3)};
  der(lambda[1:3]) = v - R_s*i[1:3];
  der(lambda[4:6]) = -R_r*i[4:6] "Shorted cage";
  der(theta_m) = w_m;

  T_e = 0.5*P*(i[1:3]*((-L_ms)*S)*i[4:6]) "(P/2) i_s^T (d L_sr / d theta_e) i_r";
  P_in = v*i[1:3];
  P_cu = R_s*(i[1:3]*i[1:3]) + R_r*(i[4:6]*i[4:6]);
  W_mag = 0.5*(i*lambda);
  der(E_in) = P_in;
  der(E_cu) = P_cu;
  der(E_mech) = T_e*w_m;

  {i_as, i_bs, i_cs, i_ar, i_br, i_cr} = i;

  assert(mod(P, 2) == 0, "InductionMotor: P = " + String(P) + ": the number of poles must be even (2, 4, 6, ...)");
  assert(L_ls > 0 and L_lr > 0 and L_m > 0, "InductionMotor: L_ls, L_lr and L_m must be > 0");

  annotation (
    experiment(StartTime=0, StopTime=1, Interval=1e-05),
    Documentation(info="<html>
<p>The electrical component of the CEMG co-simulation, the same equations as <code>fmu/InductionMotor/model.c</code>
(docs/architecture.md, section \"InductionMotor\"): the machine in natural abc coordinates (Krause, Wasynczuk &amp; Sudhoff, <i>Analysis of Electric
Machinery and Drive Systems</i>, 3rd ed., 6.2-6.4), with flux-linkage states so that the angle-dependent inductance
matrix is never differentiated:</p>
<pre>
  lambda = L(theta_e) i,   theta_e = (P/2) theta_m
  L = [L_ls I + L_ms M3, L_ms C(theta_e); L_ms C^T, L_lr I + L_ms M3],   L_ms = (2/3) L_m
  d lambda_s/dt = v_s - R_s i_s,   d lambda_r/dt = -R_r i_r
  T_e = (P/2) i_s^T (d L_sr / d theta_e) i_r
  v_as = sqrt(2/3) V_ll cos(2 pi f_s t),  v_bs, v_cs lagging by 2 pi/3 and 4 pi/3
</pre>
<p>The machine starts de-energised (zero flux linkages) at theta_m = 0. The energy integrals E_in, E_cu, E_mech and
the field energy W_mag allow the power balance P_in = P_cu + T_e w_m + dW_mag/dt to be checked.</p>
<p><code>n_substeps</code> is a parameter of the hand-written FMU's fixed-step integrator; it is declared here only so
that an FMU exported from this model has the same variables. It has no effect: the tool's solver integrates.</p>
</html>"));
end InductionMotor;
