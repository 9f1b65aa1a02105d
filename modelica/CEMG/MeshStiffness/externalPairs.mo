within CEMG.MeshStiffness;
pure function externalPairs
  "Per pair slot of an external table at the pinion angle: k_i, dk_i/dtheta_p, e_i, de_i/dtheta_p, sgn(s_i), sgn(s_i) s_i (0 beyond the table's pairs, and everywhere for a table without deviations)"
  input ExternalTable table;
  input Real theta_p(unit="rad") "Pinion angle";
  input Integer n "Number of slots returned (at least the table's n_pairs)";
  output Real k[n](each unit="N/m") "Pair stiffness k_i";
  output Real dk[n](each unit="N/(m.rad)") "dk_i/dtheta_p, the slope of the cell";
  output Real e[n](each unit="m") "Profile deviation e_i";
  output Real de[n](each unit="m/rad") "de_i/dtheta_p, the slope of the cell";
  output Real sg[n](each unit="1") "sgn(s_i), interpolated";
  output Real ss[n](each unit="m") "sgn(s_i) s_i, interpolated";
external "C" cemg_stiffness_pairs_lookup(table, theta_p, n, k, dk, e, de, sg, ss)
  annotation (IncludeDirectory="modelica://CEMG/Resources/C-Sources",
              Include="#include \"cemg_stiffness_pairs.c\"");
end externalPairs;
