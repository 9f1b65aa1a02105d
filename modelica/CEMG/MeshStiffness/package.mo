within CEMG;
package MeshStiffness
  "Mesh stiffness sources of the GearPair: K(theta_p), dK/dtheta_p and the friction shares a, b of a mesh stiffness table, each pair's k_i and profile deviation e_i, and the per-pair contact"
  annotation (Documentation(info="<html>
<p>A mesh stiffness table (format: <code>stiffness/table_file.py</code>) holds, on a uniform grid of the pinion angle
over one revolution, the total mesh stiffness <code>k_mesh</code> and, for each tooth-pair slot, the stiffness
<code>k_i</code> and the contact position <code>s_i</code> on the line of action. As in the GearPair FMU, each row is
reduced to the friction shares</p>
<pre>
  a = sum k_i sgn(s_i) / sum k_i,   b = sum k_i sgn(s_i) s_i / sum k_i   (0 where sum k_i = 0)
</pre>
<p>and K, a, b are interpolated linearly and periodically in the pinion angle; dK/dtheta_p is the slope of the
cell. <a href=\"modelica://CEMG.MeshStiffness.TableFile\">TableFile</a> reads the table file (external C object, the
same reader and checks as the FMU; the default of <a href=\"modelica://CEMG.GearPair\">GearPair</a>);
<a href=\"modelica://CEMG.MeshStiffness.Table\">Table</a> takes the data rows as a matrix parameter (pure Modelica).</p>
<p>A v2 table also holds a profile deviation <code>e_i</code> per pair slot (a spall, a pitch error; docs/faults.md).
Where any is not zero (<code>deviations</code>), a source also gives each slot's <code>k_i</code>, <code>e_i</code>,
their slopes and its friction shares <code>sgn(s_i)</code>, <code>sgn(s_i) s_i</code>, interpolated as K is, and
<a href=\"modelica://CEMG.GearPair\">GearPair</a> takes the per-pair contact
(<a href=\"modelica://CEMG.MeshStiffness.pairContact\">pairContact</a>, and
<a href=\"modelica://CEMG.MeshStiffness.staticPairContact\">staticPairContact</a> for the static start).</p>
</html>"));
end MeshStiffness;
