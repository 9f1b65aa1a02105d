within CEMG.MeshStiffness;
model Table "Mesh stiffness from the data rows of a table given as a matrix parameter (pure Modelica)"
  extends PartialMeshStiffness(
    final k_mean = sum(table[:, 2])/size(table, 1),
    crack_level = 0,
    final n_pairs = if version == 2 then div(size(table, 2) - 2, 3) else div(size(table, 2) - 2, 2),
    final deviations = hasDeviations(table, n_pairs, version));
  parameter Integer version(min=1, max=2) = 1
    "Format of the rows, as the table file's first line: 1 (theta_p, k_mesh, k_i, s_i) or 2 (then e_i for each pair)";
  parameter Real table[:, :] = [0, 3e8, 3e8, 0]
    "Data rows of a mesh stiffness table: theta_p_rad, k_mesh, k_1, s_1, ..., k_n, s_n (version 2: then e_1_m, ..., e_n_m) on the uniform grid 2 pi j/n";
protected
  constant Real pi = 3.14159265358979323846;
  final parameter Real Kab[size(table, 1) + 1, 3] = reduceRows(table, n_pairs) "K, a, b per row";
  final parameter Real P[size(table, 1) + 1, 4*n_pairs] = pairRows(table, n_pairs, version)
    "k_i, e_i, sgn(s_i), sgn(s_i) s_i per row";
equation
  (K, dK, a, b) = interpolate(Kab, theta_p);
  (k, dk, e, de, sg, ss) = interpolatePairs(P, theta_p);
  assert(tableProblem(table, version) <> 1,
    "CEMG.MeshStiffness.Table: a row must hold theta_p, k_mesh and k_i, s_i for each tooth pair (an even number >= 4 of columns), version 2 then e_i for each pair");
  assert(tableProblem(table, version) <> 2, "CEMG.MeshStiffness.Table: theta_p must be the uniform grid 2 pi j/n, j = 0..n-1");
  assert(tableProblem(table, version) <> 3, "CEMG.MeshStiffness.Table: k_mesh and the pair stiffnesses k_i must be >= 0");
end Table;
