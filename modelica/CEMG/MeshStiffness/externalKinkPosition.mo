within CEMG.MeshStiffness;
pure function externalKinkPosition
  "Kink coordinate of the pinion angle: a whole number exactly at every kink angle of an external table, continuous and increasing in between (0 when the table records no kinks)"
  input ExternalTable table;
  input Real theta_p(unit="rad") "Pinion angle";
  output Real position "Kinks passed since theta_p = 0, with the fraction of the way to the next one";
external "C" position = cemg_stiffness_table_kink_position(table, theta_p)
  annotation (IncludeDirectory="modelica://CEMG/Resources/C-Sources",
              Include="#include \"cemg_stiffness_table.c\"");
end externalKinkPosition;
