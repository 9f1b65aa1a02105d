within CEMG;
model GearPair
  "One-stage spur gear pair: lateral x/y of pinion and gear on bearings, torsion of motor rotor, pinion and gear, time-varying mesh stiffness from a table, mesh damping, sliding friction, contact loss (seed paper eqs. (16)-(24))"

  // geometry (checked against the stiffness table header)
  parameter Integer Z_p(min=5, max=1000) = 19 "Number of pinion teeth (checked against the stiffness table header)";
  parameter Integer Z_g(min=5, max=10000) = 48 "Number of gear teeth (checked against the stiffness table header)";
  parameter Real module(unit="m", min=0, max=1) = 0.0032 "Module (> 0; checked against the table header)";
  parameter Real pressure_angle(unit="deg", min=0, max=45) = 20 "Pressure angle (checked against the table header)";
  parameter Real face_width(unit="m", min=0, max=10) = 0.016 "Face width (> 0; checked against the table header)";
  // masses and inertias
  parameter Real m_p(unit="kg", min=0, max=1e6) = 0.96 "Pinion mass with its shaft (> 0; Wu, Zuo & Parey 2008)";
  parameter Real m_g(unit="kg", min=0, max=1e6) = 2.88 "Gear mass with its shaft (> 0; Wu, Zuo & Parey 2008)";
  parameter Real I_p(unit="kg.m2", min=0, max=1e6) = 4.3659e-4 "Pinion polar moment of inertia (> 0; Wu, Zuo & Parey 2008)";
  parameter Real I_g(unit="kg.m2", min=0, max=1e6) = 8.3602e-3 "Gear polar moment of inertia (> 0; Wu, Zuo & Parey 2008)";
  parameter Real J_m(unit="kg.m2", min=0, max=1e6) = 0.0131 "Motor rotor inertia (> 0; Simscape 5 hp 400 V 50 Hz preset)";
  // bearings
  parameter Real k_px(unit="N/m", min=0, max=1e14) = 6.56e8 "Pinion bearing stiffness along x (> 0)";
  parameter Real k_py(unit="N/m", min=0, max=1e14) = 6.56e8 "Pinion bearing stiffness along y, the line of action (> 0)";
  parameter Real k_gx(unit="N/m", min=0, max=1e14) = 6.56e8 "Gear bearing stiffness along x (> 0)";
  parameter Real k_gy(unit="N/m", min=0, max=1e14) = 6.56e8 "Gear bearing stiffness along y (> 0)";
  parameter Real c_px(unit="N.s/m", min=0, max=1e12) = 1800 "Pinion bearing damping along x";
  parameter Real c_py(unit="N.s/m", min=0, max=1e12) = 1800 "Pinion bearing damping along y";
  parameter Real c_gx(unit="N.s/m", min=0, max=1e12) = 1800 "Gear bearing damping along x";
  parameter Real c_gy(unit="N.s/m", min=0, max=1e12) = 1800 "Gear bearing damping along y";
  // shaft, losses, mesh
  parameter Real K_t(unit="N.m/rad", min=0, max=1e12) = 1e4 "Torsional stiffness of the motor-pinion shaft (> 0)";
  parameter Real C_t(unit="N.m.s/rad", min=0, max=1e9) = 10 "Torsional damping of the motor-pinion shaft";
  parameter Real B_v(unit="N.m.s/rad", min=0, max=1e6) = 0.002985
    "Viscous friction of the motor rotor (Simscape preset friction factor)";
  parameter Real B_p(unit="N.m.s/rad", min=0, max=1e6) = 0 "Viscous loss of the pinion shaft";
  parameter Real B_g(unit="N.m.s/rad", min=0, max=1e6) = 0 "Viscous loss of the gear shaft";
  parameter Real zeta(unit="1", min=0, max=10) = 0.07 "Mesh damping ratio: C = 2 zeta sqrt(K m_p m_g/(m_p+m_g))";
  parameter Real mu(unit="1", min=0, max=1) = 0.06 "Sliding friction coefficient of the tooth flanks";
  parameter Real backlash(unit="m", min=0, max=0.1) = 1e-4
    "Total backlash along the line of action (contact loss for -backlash <= delta <= 0)";
  // operating point and start
  parameter Real T_L(unit="N.m", min=-1e7, max=1e7) = 2.825
    "Load (brake) torque on the gear shaft; 25 lbf.in = 2.825 N.m";
  parameter Real w_m0(unit="rad/s", min=-1e5, max=1e5) = 156.71 "Initial speed of motor rotor and pinion";
  parameter Real theta_p0(unit="rad", min=-1e6, max=1e6) = 0
    "Initial pinion angle (table angle: 0 = pinion tooth 0 enters contact)";
  parameter Boolean start_static = true "Start from the static deflection under T_L (else undeformed)";
  parameter Real x_p0(unit="m", min=-0.01, max=0.01) = 0
    "Initial offset of x_p added to the start state (free-response tests)";
  parameter Real y_p0(unit="m", min=-0.01, max=0.01) = 0 "Initial offset of y_p added to the start state";
  parameter Real x_g0(unit="m", min=-0.01, max=0.01) = 0 "Initial offset of x_g added to the start state";
  parameter Real y_g0(unit="m", min=-0.01, max=0.01) = 0 "Initial offset of y_g added to the start state";
  parameter Integer n_substeps(min=1, max=1000000) = 1 "Internal RK4 steps per communication step";
  parameter Boolean split_at_kinks = true
    "End an internal RK4 step on every kink angle of the stiffness table it crosses (false: fixed steps only)";
  parameter Real pinion_runout(unit="m", min=0, max=0.01) = 0
    "Runout (eccentricity) of the pinion: a transmission error pinion_runout sin(theta_p + pinion_runout_phase) along the line of action (Velex & Maatar 1996)";
  parameter Real gear_runout(unit="m", min=0, max=0.01) = 0
    "Runout (eccentricity) of the gear: a transmission error gear_runout sin(theta_g + gear_runout_phase) along the line of action";
  parameter Real pinion_runout_phase(unit="rad", min=-10, max=10) = 0 "Phase of the pinion runout at theta_p = 0";
  parameter Real gear_runout_phase(unit="rad", min=-10, max=10) = 0 "Phase of the gear runout at theta_g = 0";
  parameter String stiffness_table = "tvms_crack00.txt;square_crack00.txt"
    "Mesh stiffness table: a path or a file name in the FMU's resources/; several candidates separated by ';', the first that exists is used";

  replaceable model MeshStiffness = CEMG.MeshStiffness.TableFile
    constrainedby CEMG.MeshStiffness.PartialMeshStiffness
    "Source of K(theta_p): the table file (default), or CEMG.MeshStiffness.Table with the rows as a matrix";

  // calculated parameters
  final parameter Real r_bp(unit="m") = 0.5*module*Z_p*cos(alpha) "Pinion base radius m Z_p cos(alpha)/2";
  final parameter Real r_bg(unit="m") = 0.5*module*Z_g*cos(alpha) "Gear base radius m Z_g cos(alpha)/2";
  final parameter Real k_mesh_mean(unit="N/m") = stiffness.k_mean "Mean mesh stiffness of the table";
  final parameter Real crack_level(unit="%") = stiffness.crack_level "Crack level recorded in the table header";

  input Real T_e(unit="N.m", min=-1e7, max=1e7, start=0)
    "Motor electromagnetic torque from the electrical FMU (held over a communication step)";

  output Real w_m(unit="rad/s") "Motor rotor speed (to the electrical FMU)";
  output Real theta_m(unit="rad") "Motor rotor angle";
  output Real y_p(unit="m") "Pinion bearing displacement along the line of action (reference vibration channel)";
  output Real y_g(unit="m") "Gear bearing displacement along the line of action";
  output Real x_p(unit="m") "Pinion bearing displacement off the line of action";
  output Real x_g(unit="m") "Gear bearing displacement off the line of action";
  output Real a_yp(unit="m/s2") "Pinion acceleration along y (accelerometer)";
  output Real theta_p(unit="rad") "Pinion angle (table angle; tachometer for TSA)";
  output Real theta_g(unit="rad") "Gear angle";
  output Real w_p(unit="rad/s") "Pinion speed";
  output Real w_g(unit="rad/s") "Gear speed";
  output Real N_mesh(unit="N") "Dynamic mesh force along the line of action";
  output Real K_mesh(unit="N/m") "Current mesh stiffness K(theta_p)";
  output Real delta(unit="m") "Mesh deflection y_p - y_g + r_bp theta_p - r_bg theta_g";
  output Real F_fric(unit="N") "Total sliding friction force along x (on the gear; the pinion gets -F_fric)";
  output Real T_shaft(unit="N.m") "Torque in the motor-pinion shaft";
  output Real E_Te(unit="J") "Input work of T_e on the motor rotor, integral of T_e w_m";
  output Real E_load(unit="J") "Work done against the load, integral of T_L w_g";
  output Real E_bearing(unit="J") "Energy dissipated in the bearing dampers";
  output Real E_mesh_damp(unit="J") "Energy dissipated by the mesh damping (and the no-tension clamp)";
  output Real E_shaft_damp(unit="J") "Energy dissipated in the shaft damping C_t";
  output Real E_visc(unit="J") "Energy dissipated by the viscous losses B_v, B_p, B_g";
  output Real E_fric(unit="J") "Energy dissipated by sliding friction";
  output Real W_param(unit="J") "Work done by the time-varying mesh stiffness, integral of 1/2 dK/dt d_e^2";
  output Real E_kin(unit="J") "Kinetic energy";
  output Real E_pot(unit="J") "Potential energy of bearings, shaft and mesh";
  output Real E_balance(unit="J") "Residual of the energy balance (0 up to the integration error)";

protected
  constant Real pi = 3.14159265358979323846;
  final parameter Real alpha(unit="rad") = pressure_angle*pi/180 "Pressure angle";
  final parameter Real tan_alpha = tan(alpha);
  final parameter Real m_e(unit="kg") = m_p*m_g/(m_p + m_g) "Equivalent mass of the mesh";
  final parameter Boolean pairs = stiffness.deviations
    "Per-pair contact: the table holds profile deviations e_i (docs/faults.md, The equations)";

  MeshStiffness stiffness(
    fileName=stiffness_table, Z_p=Z_p, Z_g=Z_g, module=module, pressure_angle=pressure_angle,
    face_width=face_width, split_at_kinks=split_at_kinks, theta_p=theta_p) "Mesh stiffness source";

  // start state (computed in the initialisation from the stiffness at theta_p0, as the FMU does)
  final parameter Real w_g0(unit="rad/s") = w_m0*r_bp/r_bg "Initial gear speed";
  final parameter Real T_g0(unit="N.m") = T_L + B_g*w_g0 "Static torque on the gear";
  parameter Real K_0(unit="N/m", fixed=false) "K at theta_p0";
  parameter Real a_0(unit="1", fixed=false) "Friction share a at theta_p0";
  parameter Real b_0(unit="m", fixed=false) "Friction arm share b at theta_p0";
  parameter Real arm_0(unit="m", fixed=false) "Static moment arm of the mesh force on the gear, with friction";
  parameter Real N_0(unit="N", fixed=false) "Static mesh force";
  parameter Real F_0(unit="N", fixed=false) "Static friction force";
  parameter Real M_p0(unit="N.m", fixed=false) "Static friction moment on the pinion";
  parameter Real delta_0(unit="m", fixed=false) "Static mesh deflection";
  parameter Real e_r0(unit="m", fixed=false) "Runout at the start (theta_g from the undeformed mesh, as the FMU)";
  parameter Real T_s0(unit="N.m", fixed=false) "Static shaft torque";
  parameter Real E_stored0(unit="J", fixed=false) "Stored energy at the start";
  // the start with per-pair contact (a table with deviations): the FMU's static_deflection and its friction rounds
  parameter Real N_pairs0(unit="N", fixed=false) "Static mesh force with per-pair contact";
  parameter Real a_pairs0(unit="1", fixed=false) "Friction share of the loaded pairs at the start";
  parameter Real b_pairs0(unit="m", fixed=false) "Friction arm share of the loaded pairs at the start";
  parameter Real delta_pairs0(unit="m", fixed=false) "Static mesh deflection with per-pair contact";

  Real v_xp(unit="m/s") "der(x_p)";
  Real v_yp(unit="m/s") "der(y_p)";
  Real v_xg(unit="m/s") "der(x_g)";
  Real v_yg(unit="m/s") "der(y_g)";
  Real ddelta(unit="m/s") "Rate of the mesh deflection";
  Real C_mesh(unit="N.s/m") "Mesh damping 2 zeta sqrt(K m_e)";
  Real d_e(unit="m") "Elastic mesh deflection: delta - e_r on the drive flanks, delta + backlash on the back flanks, else 0";
  Real e_r(unit="m") "Runout of pinion and gear on the line of action (docs/faults.md)";
  Real de_r(unit="m/s") "Rate of e_r";
  Real M_p(unit="N.m") "Friction moment on the pinion";
  Real M_g(unit="N.m") "Friction moment on the gear";
  Real F_el(unit="N") "Elastic mesh force: K d_e, or sum k_i max(d_i, 0) with per-pair contact";
  Real f_a(unit="1") "Friction share of the force in contact";
  Real f_b(unit="m") "Friction arm share of the force in contact";
  Real Kd2(unit="J") "Twice the mesh's potential energy: K d_e^2, or sum k_i max(d_i, 0)^2";
  Real F_pairs(unit="N") "sum k_i max(d_i, 0), d_i = delta - e_i - e_r (per-pair contact)";
  Real K_c(unit="N/m") "Stiffness of the pairs in contact (per-pair contact)";
  Real a_pairs(unit="1") "Friction share of the pairs in contact";
  Real b_pairs(unit="m") "Friction arm share of the pairs in contact";
  Real Kd2_pairs(unit="J") "sum k_i max(d_i, 0)^2";
  Real P_pairs(unit="W") "Power of the time-varying mesh with per-pair contact (the rate of W_param)";

initial equation
  K_0 = stiffness.K;
  a_0 = stiffness.a;
  b_0 = stiffness.b;
  arm_0 = r_bg + mu*(r_bg*tan_alpha*a_0 - b_0);
  e_r0 = pinion_runout*sin(theta_p0 + pinion_runout_phase) + gear_runout*sin(theta_p0*r_bp/r_bg + gear_runout_phase);
  (N_pairs0, a_pairs0, b_pairs0, delta_pairs0) = CEMG.MeshStiffness.staticPairContact(stiffness.k, stiffness.e,
    stiffness.sg, stiffness.ss, e_r0, T_g0, mu, r_bg, tan_alpha, a_0, b_0);
  N_0 = if not start_static then 0 elseif T_g0 >= 0 then (if pairs then N_pairs0 else T_g0/arm_0) else T_g0/r_bg;
  F_0 = if start_static and T_g0 >= 0 then mu*N_0*(if pairs then a_pairs0 else a_0) else 0;
  M_p0 = if start_static and T_g0 >= 0 then
    mu*N_0*(if pairs then r_bp*tan_alpha*a_pairs0 + b_pairs0 else r_bp*tan_alpha*a_0 + b_0) else 0;
  delta_0 = if N_0 > 0 then (if pairs then delta_pairs0 else N_0/K_0 + e_r0) elseif N_0 < 0 then N_0/K_0 - backlash
    else 0;
  T_s0 = if start_static then r_bp*N_0 + M_p0 + B_p*w_m0 else 0;
  x_p = -F_0/k_px + x_p0;
  y_p = -N_0/k_py + y_p0;
  x_g = F_0/k_gx + x_g0;
  y_g = N_0/k_gy + y_g0;
  theta_p = theta_p0;
  theta_g = (r_bp*theta_p0 - N_0/k_py - N_0/k_gy - delta_0)/r_bg;
  theta_m = theta_p0 + T_s0/K_t;
  v_xp = 0;
  v_yp = 0;
  v_xg = 0;
  v_yg = 0;
  w_m = w_m0;
  w_p = w_m0;
  w_g = w_g0;
  E_Te = 0;
  E_load = 0;
  E_bearing = 0;
  E_mesh_damp = 0;
  E_shaft_damp = 0;
  E_visc = 0;
  E_fric = 0;
  W_param = 0;
  E_stored0 = E_kin + E_pot;

equation
  assert(module > 0 and face_width > 0 and pressure_angle > 0 and m_p > 0 and m_g > 0 and I_p > 0 and I_g > 0
    and J_m > 0 and k_px > 0 and k_py > 0 and k_gx > 0 and k_gy > 0 and K_t > 0,
    "CEMG.GearPair: module, face_width, pressure_angle, the masses and inertias, the bearing stiffnesses and K_t must be > 0");
  assert(not (start_static and T_g0 >= 0) or arm_0 > 0,
    "CEMG.GearPair: start_static: friction mu reverses the static mesh moment at theta_p0; no static equilibrium");
  assert(N_0 == 0 or K_0 > 0,
    "CEMG.GearPair: start_static: the mesh stiffness is zero at theta_p0; no static deflection exists (set start_static = false or another theta_p0)");

  // kinematics
  der(x_p) = v_xp;
  der(y_p) = v_yp;
  der(x_g) = v_xg;
  der(y_g) = v_yg;
  der(theta_m) = w_m;
  der(theta_p) = w_p;
  der(theta_g) = w_g;

  // mesh deflection along the line of action and its rate (seed eq. (20)); mesh damping (seed eq. (21))
  K_mesh = stiffness.K;
  delta = y_p - y_g + r_bp*theta_p - r_bg*theta_g;
  ddelta = v_yp - v_yg + r_bp*w_p - r_bg*w_g;
  // runout (eccentricity) of pinion and gear projected on the line of action: an initial separation of every
  // pair alike (Velex & Maatar, JSV 191 (1996) 629-660; docs/faults.md); the damping acts on the rate of
  // delta - e_r.
  e_r = pinion_runout*sin(theta_p + pinion_runout_phase) + gear_runout*sin(theta_g + gear_runout_phase);
  de_r = pinion_runout*w_p*cos(theta_p + pinion_runout_phase) + gear_runout*w_g*cos(theta_g + gear_runout_phase);
  // per-pair contact (pairs: a table with profile deviations e_i, the FMU's pair_contacts): d_i = delta - e_i - e_r,
  // F_el = sum k_i max(d_i, 0), the damping from the stiffness in contact K_c, friction shares N_i = N k_i d_i/F_el
  // (Velex & Maatar 1996; docs/faults.md, The equations). It holds for delta >= -backlash; the back flanks, which
  // the deviations do not touch, are the whole mesh's as below.
  (F_pairs, K_c, a_pairs, b_pairs, Kd2_pairs, P_pairs) = CEMG.MeshStiffness.pairContact(stiffness.k, stiffness.dk,
    stiffness.e, stiffness.de, stiffness.sg, stiffness.ss, delta, e_r, de_r, w_p);
  // else the whole mesh: drive flanks (delta > e_r), back flanks (delta < -backlash), else contact loss (N = 0); a
  // contact only pushes. Conditions are noEvent(): the FMU's fixed-step integrator does not locate them either.
  d_e = noEvent(if delta - e_r > 0 then delta - e_r elseif delta < -backlash then delta + backlash else 0);
  F_el = noEvent(if pairs and delta >= -backlash then F_pairs else K_mesh*d_e);
  Kd2 = noEvent(if pairs and delta >= -backlash then Kd2_pairs else K_mesh*d_e^2);
  C_mesh = 2*zeta*sqrt(noEvent(if pairs and delta >= -backlash then K_c else K_mesh)*m_e);
  N_mesh = noEvent(if (pairs and delta >= -backlash) or delta - e_r > 0 then max(F_el + C_mesh*(ddelta - de_r), 0)
    elseif delta < -backlash then min(F_el + C_mesh*ddelta, 0) else 0);
  // sliding friction on the drive flanks, shared in proportion to the pair forces (the pair stiffness without
  // deviations), sign reversing at the pitch point (seed eqs. (23)-(24)); moment arms r_b tan(alpha) +/- s_i
  f_a = noEvent(if pairs and delta >= -backlash then a_pairs else stiffness.a);
  f_b = noEvent(if pairs and delta >= -backlash then b_pairs else stiffness.b);
  F_fric = noEvent(if (pairs and delta >= -backlash) or delta - e_r > 0 then mu*N_mesh*f_a else 0);
  M_p = noEvent(if (pairs and delta >= -backlash) or delta - e_r > 0 then mu*N_mesh*(r_bp*tan_alpha*f_a + f_b) else 0);
  M_g = noEvent(if (pairs and delta >= -backlash) or delta - e_r > 0 then mu*N_mesh*(r_bg*tan_alpha*f_a - f_b) else 0);
  T_shaft = K_t*(theta_m - theta_p) + C_t*(w_m - w_p);

  // lateral motion on the bearings (seed eqs. (16)-(19))
  m_p*der(v_xp) = -k_px*x_p - c_px*v_xp - F_fric;
  m_p*der(v_yp) = -k_py*y_p - c_py*v_yp - N_mesh;
  m_g*der(v_xg) = -k_gx*x_g - c_gx*v_xg + F_fric;
  m_g*der(v_yg) = -k_gy*y_g - c_gy*v_yg + N_mesh;
  a_yp = der(v_yp);
  // torsion of motor rotor, pinion and gear (seed eq. (22) and the torsional parts of (16)-(19))
  J_m*der(w_m) = T_e - T_shaft - B_v*w_m;
  I_p*der(w_p) = T_shaft - r_bp*N_mesh - M_p - B_p*w_p;
  I_g*der(w_g) = r_bg*N_mesh + M_g - T_L - B_g*w_g;

  // energy flows and the balance E_Te + W_param = (E_kin + E_pot - E_stored0) + losses + E_load
  der(E_Te) = T_e*w_m;
  der(E_load) = T_L*w_g;
  der(E_bearing) = c_px*v_xp^2 + c_py*v_yp^2 + c_gx*v_xg^2 + c_gy*v_yg^2;
  der(E_mesh_damp) = (N_mesh - F_el)*ddelta;
  der(E_shaft_damp) = C_t*(w_m - w_p)^2;
  der(E_visc) = B_v*w_m^2 + B_p*w_p^2 + B_g*w_g^2;
  der(E_fric) = F_fric*(v_xp - v_xg) + M_p*w_p - M_g*w_g;
  der(W_param) = noEvent(if pairs and delta >= -backlash then P_pairs
    else 0.5*stiffness.dK*w_p*d_e^2 - (if delta - e_r > 0 then K_mesh*d_e*de_r else 0));
  E_kin = 0.5*(m_p*(v_xp^2 + v_yp^2) + m_g*(v_xg^2 + v_yg^2) + J_m*w_m^2 + I_p*w_p^2 + I_g*w_g^2);
  E_pot = 0.5*(k_px*x_p^2 + k_py*y_p^2 + k_gx*x_g^2 + k_gy*y_g^2 + K_t*(theta_m - theta_p)^2 + Kd2);
  E_balance = E_Te + W_param - (E_kin + E_pot - E_stored0) - E_bearing - E_mesh_damp - E_shaft_damp - E_visc
    - E_fric - E_load;

  annotation (
    experiment(StartTime=0, StopTime=1, Interval=1e-05),
    Documentation(info="<html>
<p>The mechanical component of the CEMG co-simulation, the same equations as <code>fmu/GearPair/model.c</code>
(docs/architecture.md, section GearPair). y is the line of action, positive in the direction in which the pinion (driving) pushes the gear;
x is perpendicular to it. theta_p, theta_g and theta_m are positive in the running sense of each body.</p>
<pre>
  delta = y_p - y_g + r_bp theta_p - r_bg theta_g
  e_r   = pinion_runout sin(theta_p + pinion_runout_phase) + gear_runout sin(theta_g + gear_runout_phase)
  d_e   = delta - e_r (delta &gt; e_r), delta + backlash (delta &lt; -backlash), 0 otherwise (contact loss)
  N     = K(theta_p) d_e + C(theta_p) (d(delta)/dt - de_r/dt), clamped to N &gt;= 0 on the drive flanks, N &lt;= 0 on the back flanks
  C     = 2 zeta sqrt(K m_p m_g/(m_p + m_g))
  F_f   = mu N a,  M_p = mu N (r_bp tan(alpha) a + b),  M_g = mu N (r_bg tan(alpha) a - b)   (drive flanks only)
  m_p x_p'' = -k_px x_p - c_px x_p' - F_f       m_g x_g'' = -k_gx x_g - c_gx x_g' + F_f
  m_p y_p'' = -k_py y_p - c_py y_p' - N         m_g y_g'' = -k_gy y_g - c_gy y_g' + N
  T_s = K_t (theta_m - theta_p) + C_t (w_m - w_p)
  J_m w_m' = T_e - T_s - B_v w_m
  I_p w_p' = T_s - r_bp N - M_p - B_p w_p
  I_g w_g' = r_bg N + M_g - T_L - B_g w_g
</pre>
<p>With a table that holds profile deviations e_i (a v2 table: a spall, a pitch error), each tooth pair carries its
own contact, as in the FMU (the initial separations of Velex &amp; Maatar, JSV 191 (1996) 629-660; docs/faults.md,
The equations); on the back flanks (delta &lt; -backlash) the whole mesh acts as above:</p>
<pre>
  d_i  = delta - e_i(theta_p) - e_r,   F_el = sum k_i max(d_i, 0),   K_c = sum of k_i with d_i &gt; 0
  N    = max(F_el + 2 zeta sqrt(K_c m_e) (d(delta)/dt - de_r/dt), 0)
  friction of pair i: mu N_i sgn(s_i), N_i = N k_i d_i / F_el, moment arms as above
  W_param' = sum_i [1/2 dk_i/dt d_i^2 - k_i d_i (de_i/dt + de_r/dt)],   E_pot (mesh) = 1/2 sum k_i max(d_i, 0)^2
</pre>
<p>The static start then solves sum k_i max(delta - e_i - e_r, 0) = N with the pairs taken in the order of their
offsets, and the friction shares of the loaded pairs from three fixed-point rounds, as the FMU.</p>
<p>K, a and b come from the mesh stiffness table (<a href=\"modelica://CEMG.MeshStiffness\">CEMG.MeshStiffness</a>):
by default the file <code>stiffness_table</code> is read by an external C object with the FMU's reader and checks
(the header's geometry must match Z_p, Z_g, module, pressure_angle and face_width); redeclare
<code>MeshStiffness</code> as <code>CEMG.MeshStiffness.Table(table=...)</code> to give the rows as a matrix.
Relative names in <code>stiffness_table</code> are looked up in the working directory and in the project's
<code>fmu/GearPair/resources</code> (the FMU looks in its <code>resources/</code>).</p>
<p>Start: both gears turn at w_m0; with start_static, every elastic element carries the static load of T_L (and of
the viscous and friction torques at w_m0), computed from the stiffness at theta_p0. The energy outputs integrate the
power flows; E_balance is the residual of the energy identity.</p>
<p><code>n_substeps</code> is a parameter of the hand-written FMU's integrator, declared here only so that an FMU
exported from this model has the same variables; it has no effect. <code>split_at_kinks</code> makes every crossing
of a kink angle of the table (contact transitions and pitch point, header key kink_angles_rad) a state event of
CEMG.MeshStiffness.TableFile, as the FMU ends an RK4 step there; CEMG.MeshStiffness.Table (rows as a matrix)
knows no kink angles and makes no events.</p>
</html>"));
end GearPair;
