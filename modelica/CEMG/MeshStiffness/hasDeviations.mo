within CEMG.MeshStiffness;
pure function hasDeviations "Whether the data rows of a table hold a profile deviation e_i that is not 0"
  input Real table[:, :] "Data rows: theta_p_rad, k_mesh, k_1, s_1, ..., k_n, s_n, then e_1, ..., e_n";
  input Integer n_pairs "Number of pair slots n";
  input Integer version "Format of the rows: 1 (no e_i columns: false) or 2";
  output Boolean deviations "true: some e_i != 0";
algorithm
  deviations := false;
  for j in 1:(if version == 2 then size(table, 1) else 0) loop
    for i in 1:n_pairs loop
      if table[j, 2 + 2*n_pairs + i] <> 0 then
        deviations := true;
      end if;
    end for;
  end for;
end hasDeviations;
