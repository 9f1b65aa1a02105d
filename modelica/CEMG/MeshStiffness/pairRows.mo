within CEMG.MeshStiffness;
function pairRows
  "Rows theta_p, k_mesh, k_1, s_1, ... (v2: then e_1 ... e_n) of a table to k_i, e_i, sgn(s_i), sgn(s_i) s_i per row and pair (row n + 1 repeats row 1), as the FMU's reader keeps them for a v2 table"
  input Real table[:, :] "Data rows: theta_p_rad, k_mesh, k_1, s_1, ..., k_n, s_n (version 2: then e_1, ..., e_n)";
  input Integer n_pairs "Number of pair slots n of the rows";
  input Integer version "1: no deviation columns (e_i = 0), 2: the e_i columns follow";
  output Real P[size(table, 1) + 1, 4*n_pairs]
    "Per row: k_1..k_n (N/m), e_1..e_n (m), sgn(s_1)..sgn(s_n), sgn(s_1) s_1..sgn(s_n) s_n (m)";
protected
  Integer n = size(table, 1);
  Real sg;
algorithm
  for j in 1:n loop
    for i in 1:n_pairs loop
      sg := if table[j, 2 + 2*i] > 0 then 1 else if table[j, 2 + 2*i] < 0 then -1 else 0;
      P[j, i] := table[j, 1 + 2*i];
      P[j, n_pairs + i] := if version == 2 then table[j, 2 + 2*n_pairs + i] else 0;
      P[j, 2*n_pairs + i] := sg;
      P[j, 3*n_pairs + i] := sg*table[j, 2 + 2*i];
    end for;
  end for;
  P[n + 1, :] := P[1, :];
end pairRows;
