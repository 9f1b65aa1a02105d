within CEMG.MeshStiffness;
pure function staticPairContact
  "Static mesh force and deflection with per-pair contact, as the FMU's start: the root delta of sum k_i max(delta - o_i, 0) = N (o_i = e_i + e_r, the pairs taken in the order of their offsets), the friction shares of the loaded pairs from three fixed-point rounds of the gear's moment balance r_bg N + M_g(N) = T_g"
  input Real k[:](each unit="N/m") "Pair stiffness k_i at the start angle";
  input Real e[size(k, 1)](each unit="m") "Profile deviation e_i";
  input Real sg[size(k, 1)](each unit="1") "sgn(s_i)";
  input Real ss[size(k, 1)](each unit="m") "sgn(s_i) s_i";
  input Real e_r(unit="m") "Runout at the start";
  input Real T_g(unit="N.m") "Static torque on the gear (>= 0: drive flanks)";
  input Real mu(unit="1") "Sliding friction coefficient";
  input Real r_bg(unit="m") "Gear base radius";
  input Real tan_alpha(unit="1") "tan of the pressure angle";
  input Real a(unit="1") "The table's friction share at the start angle (the first round)";
  input Real b(unit="m") "The table's friction arm share at the start angle";
  output Real N(unit="N") "Static mesh force";
  output Real fa(unit="1") "Friction share of the loaded pairs (the shares of the last round)";
  output Real fb(unit="m") "Friction arm share of the loaded pairs";
  output Real delta(unit="m") "Static mesh deflection that carries N";
protected
  Real arm;
  Real fa2;
  Real fb2;
algorithm
  arm := r_bg + mu*(r_bg*tan_alpha*a - b);
  N := T_g/arm;
  fa := a;
  fb := b;
  // three rounds, written out (the FMU's loop of 3)
  (delta, fa, fb) := staticDeflection(k, e, sg, ss, e_r, N);
  arm := r_bg + mu*(r_bg*tan_alpha*fa - fb);
  if arm > 0 then
    N := T_g/arm;
  end if;
  (delta, fa, fb) := staticDeflection(k, e, sg, ss, e_r, N);
  arm := r_bg + mu*(r_bg*tan_alpha*fa - fb);
  if arm > 0 then
    N := T_g/arm;
  end if;
  (delta, fa, fb) := staticDeflection(k, e, sg, ss, e_r, N);
  arm := r_bg + mu*(r_bg*tan_alpha*fa - fb);
  if arm > 0 then
    N := T_g/arm;
  end if;
  (delta, fa2, fb2) := staticDeflection(k, e, sg, ss, e_r, N);
end staticPairContact;
