within CEMG.MeshStiffness;
pure function externalHasDeviations "Whether an external table holds profile deviations e_i that are not all 0 (a v2 table)"
  input ExternalTable table;
  output Boolean deviations "true: some e_i != 0";
external "C" deviations = cemg_stiffness_pairs_has_deviations(table)
  annotation (IncludeDirectory="modelica://CEMG/Resources/C-Sources",
              Include="#include \"cemg_stiffness_pairs.c\"");
end externalHasDeviations;
