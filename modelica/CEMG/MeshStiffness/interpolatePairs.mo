within CEMG.MeshStiffness;
pure function interpolatePairs
  "Linear periodic interpolation of each pair's k_i, e_i and friction shares (rows of pairRows) in the pinion angle, as the FMU's cemg_table_pairs"
  input Real P[:, :] "Rows of pairRows on the uniform grid 2 pi j/n, j = 0..n (row n + 1 repeats row 1)";
  input Real theta_p(unit="rad") "Pinion angle";
  output Real k[div(size(P, 2), 4)](each unit="N/m") "Pair stiffness k_i";
  output Real dk[div(size(P, 2), 4)](each unit="N/(m.rad)") "dk_i/dtheta_p, the slope of the cell";
  output Real e[div(size(P, 2), 4)](each unit="m") "Profile deviation e_i";
  output Real de[div(size(P, 2), 4)](each unit="m/rad") "de_i/dtheta_p, the slope of the cell";
  output Real sg[div(size(P, 2), 4)](each unit="1") "sgn(s_i), interpolated";
  output Real ss[div(size(P, 2), 4)](each unit="m") "sgn(s_i) s_i, interpolated";
protected
  constant Real pi = 3.14159265358979323846;
  Integer n = size(P, 1) - 1;
  Integer np = div(size(P, 2), 4);
  Real inv_dth = n/(2*pi);
  Real u;
  Integer j;
  Real f;
algorithm
  u := theta_p*inv_dth;
  u := u - n*floor(u/n);
  if not (u >= 0 and u < n) then
    u := 0 "a non-finite angle, as the FMU: no out-of-range index";
  end if;
  j := integer(u);
  if j >= n then
    j := n - 1;
  end if;
  if j < 0 then
    j := 0;
  end if;
  f := u - j;
  for i in 1:np loop
    k[i] := P[j + 1, i] + f*(P[j + 2, i] - P[j + 1, i]);
    dk[i] := (P[j + 2, i] - P[j + 1, i])*inv_dth;
    e[i] := P[j + 1, np + i] + f*(P[j + 2, np + i] - P[j + 1, np + i]);
    de[i] := (P[j + 2, np + i] - P[j + 1, np + i])*inv_dth;
    sg[i] := P[j + 1, 2*np + i] + f*(P[j + 2, 2*np + i] - P[j + 1, 2*np + i]);
    ss[i] := P[j + 1, 3*np + i] + f*(P[j + 2, 3*np + i] - P[j + 1, 3*np + i]);
  end for;
end interpolatePairs;
