within CEMG.MeshStiffness;
pure function pairContact
  "Drive-flank contact of every tooth pair with its initial separation (Velex & Maatar, JSV 191 (1996) 629-660; docs/faults.md, The equations): d_i = delta - e_i - e_r, the elastic force, the stiffness in contact, the friction shares, the mesh energy and the power of the time-varying mesh, as the FMU's pair_contacts"
  input Real k[:](each unit="N/m") "Pair stiffness k_i";
  input Real dk[size(k, 1)](each unit="N/(m.rad)") "dk_i/dtheta_p";
  input Real e[size(k, 1)](each unit="m") "Profile deviation e_i";
  input Real de[size(k, 1)](each unit="m/rad") "de_i/dtheta_p";
  input Real sg[size(k, 1)](each unit="1") "sgn(s_i)";
  input Real ss[size(k, 1)](each unit="m") "sgn(s_i) s_i";
  input Real delta(unit="m") "Mesh deflection along the line of action";
  input Real e_r(unit="m") "Runout on the line of action (shifts every pair alike)";
  input Real de_r(unit="m/s") "Rate of e_r";
  input Real w_p(unit="rad/s") "Pinion speed";
  output Real F_el(unit="N") "Elastic mesh force sum k_i max(d_i, 0)";
  output Real K_c(unit="N/m") "Stiffness in contact: sum of k_i with d_i > 0";
  output Real fa(unit="1") "Friction share sum w_i sgn(s_i), w_i = k_i d_i / F_el (0 without contact)";
  output Real fb(unit="m") "Friction arm share sum w_i sgn(s_i) s_i";
  output Real Kd2(unit="J") "sum k_i max(d_i, 0)^2, twice the mesh's potential energy";
  output Real P_mesh(unit="W")
    "Power of the time-varying mesh, sum over the pairs in contact of 1/2 dk_i/dt d_i^2 - k_i d_i (de_i/dt + de_r/dt)";
protected
  Real d;
  Real f;
  Real A;
  Real B;
algorithm
  F_el := 0;
  K_c := 0;
  A := 0;
  B := 0;
  Kd2 := 0;
  P_mesh := 0;
  for i in 1:size(k, 1) loop
    d := delta - e[i] - e_r;
    if k[i] > 0 and d > 0 then
      f := k[i]*d;
      F_el := F_el + f;
      K_c := K_c + k[i];
      A := A + f*sg[i];
      B := B + f*ss[i];
      Kd2 := Kd2 + f*d;
      P_mesh := P_mesh + 0.5*dk[i]*w_p*d*d - f*(de[i]*w_p + de_r);
    end if;
  end for;
  fa := if F_el > 0 then A/F_el else 0;
  fb := if F_el > 0 then B/F_el else 0;
end pairContact;
