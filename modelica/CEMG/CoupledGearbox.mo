within CEMG;
model CoupledGearbox
  "The induction motor driving the spur gear pair, connected as the co-simulation connects the two FMUs"
  replaceable model MeshStiffness = CEMG.MeshStiffness.TableFile
    constrainedby CEMG.MeshStiffness.PartialMeshStiffness
    "Source of the mesh stiffness of the gear pair (default: the table file mechanical.stiffness_table)";
  CEMG.InductionMotor electrical(w_m=mechanical.w_m) "The electrical FMU's model (alias 'electrical' of the scenarios)";
  CEMG.GearPair mechanical(redeclare model MeshStiffness = MeshStiffness, T_e=electrical.T_e)
    "The mechanical FMU's model (alias 'mechanical' of the scenarios)";
  annotation (
    experiment(StartTime=0, StopTime=5, Interval=1e-05),
    Documentation(info="<html>
<p>The coupled electromechanical gearbox of the scenarios in <code>study/scenarios/</code>: the connections
<code>mechanical.T_e = electrical.T_e</code> and <code>electrical.w_m = mechanical.w_m</code>, here as equations
of one model, which the co-simulation master approximates with a fixed communication step (10 us,
Gauss-Seidel, mechanical first). The component names are the scenario aliases, so that the results have the same
names (<code>mechanical.y_p</code>, <code>electrical.i_as</code>, ...).</p>
<p>The motor starts de-energised while the gears start at <code>w_m0</code> with the static deflection under
<code>T_L</code>; the electrical start transient is over after about 0.5 s (the scenarios simulate 1 s before they
log). Set the load, the table and the machine as modifiers, e.g.
<code>CoupledGearbox(mechanical(T_L=5.649, stiffness_table=\"/path/to/tvms_crack40.txt\"))</code>.</p>
</html>"));
end CoupledGearbox;
