within CEMG.MeshStiffness;
model TableFile "Mesh stiffness from a table file (the same reader, checks and interpolation as the GearPair FMU)"
  extends PartialMeshStiffness(
    final k_mean = externalMean(table),
    final crack_level = externalCrackLevel(table));
protected
  parameter ExternalTable table = ExternalTable(fileName, Z_p, Z_g, module, pressure_angle, face_width)
    "The table, read once";
  Integer kink "Kinks passed (integer() makes every crossing of a kink angle a state event, docs/kinks.md)";
equation
  (K, dK, a, b) = externalLookup(table, theta_p);
  kink = if split_at_kinks then integer(externalKinkPosition(table, theta_p)) else 0;
end TableFile;
