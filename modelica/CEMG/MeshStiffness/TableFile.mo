within CEMG.MeshStiffness;
model TableFile "Mesh stiffness from a table file (the same reader, checks and interpolation as the GearPair FMU)"
  extends PartialMeshStiffness(
    final k_mean = externalMean(table),
    final crack_level = externalCrackLevel(table),
    final n_pairs = 16 "the reader's limit on n_pairs (CEMG_MAX_PAIRS); the slots beyond the table's read 0",
    final deviations = externalHasDeviations(table));
protected
  parameter ExternalTable table = ExternalTable(fileName, Z_p, Z_g, module, pressure_angle, face_width)
    "The table, read once";
  Integer kink "Kinks passed (integer() makes every crossing of a kink angle a state event, docs/kinks.md)";
equation
  (K, dK, a, b) = externalLookup(table, theta_p);
  (k, dk, e, de, sg, ss) = externalPairs(table, theta_p, n_pairs);
  kink = if split_at_kinks then integer(externalKinkPosition(table, theta_p)) else 0;
end TableFile;
