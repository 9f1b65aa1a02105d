within CEMG.MeshStiffness;
function reduceRows
  "Rows theta_p, k_mesh, k_1, s_1, ... of a table to K, a, b per row (row n + 1 repeats row 1), as the FMU's reader"
  input Real table[:, :] "Data rows of a table: theta_p_rad, k_mesh, k_1, s_1, ..., k_n, s_n (further columns ignored)";
  input Integer n_pairs = div(size(table, 2) - 2, 2) "Number of pair slots n (a v2 row's e_i columns follow them)";
  output Real Kab[size(table, 1) + 1, 3] "K, a = sum k_i sgn(s_i)/sum k_i, b = sum k_i sgn(s_i) s_i/sum k_i";
protected
  Integer n = size(table, 1);
  Integer np = n_pairs;
  Real sk;
  Real sa;
  Real sb;
  Real sg;
algorithm
  for j in 1:n loop
    sk := 0;
    sa := 0;
    sb := 0;
    for i in 1:np loop
      sg := if table[j, 2 + 2*i] > 0 then 1 else if table[j, 2 + 2*i] < 0 then -1 else 0;
      sk := sk + table[j, 1 + 2*i];
      sa := sa + table[j, 1 + 2*i]*sg;
      sb := sb + table[j, 1 + 2*i]*sg*table[j, 2 + 2*i];
    end for;
    Kab[j, 1] := table[j, 2];
    Kab[j, 2] := if sk > 0 then sa/sk else 0;
    Kab[j, 3] := if sk > 0 then sb/sk else 0;
  end for;
  Kab[n + 1, :] := Kab[1, :];
end reduceRows;
