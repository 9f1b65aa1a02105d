within CEMG.MeshStiffness;
pure function tableProblem "0 for a valid matrix of table rows; else 1 (columns), 2 (angle grid) or 3 (negative stiffness)"
  input Real table[:, :] "Data rows: theta_p_rad, k_mesh, k_1, s_1, ..., k_n, s_n (version 2: then e_1, ..., e_n)";
  input Integer version = 1 "Format of the rows: 1, or 2 (with the e_i columns)";
  output Integer problem;
protected
  constant Real pi = 3.14159265358979323846;
  Integer n = size(table, 1);
  Integer nc = size(table, 2);
  Integer np = if version == 2 then div(nc - 2, 3) else div(nc - 2, 2);
algorithm
  problem := 0;
  if np < 1 or nc <> 2 + (if version == 2 then 3 else 2)*np then
    problem := 1;
  else
    for j in 1:n loop
      if abs(table[j, 1] - 2*pi*(j - 1)/n) > 1e-9*(1 + 2*pi*(j - 1)/n) then
        problem := 2;
      end if;
      for c in 2:nc loop
        if c == 2 or (c <= 2 + 2*np and mod(c, 2) == 1) then
          if table[j, c] < 0 then
            problem := 3;
          end if;
        end if;
      end for;
    end for;
  end if;
end tableProblem;
