within CEMG.MeshStiffness;
pure function staticDeflection
  "The static mesh deflection delta that carries the force N > 0 with per-pair contact: the root of sum k_i max(delta - o_i, 0) = N, o_i = e_i + e_r (piecewise linear and increasing in delta), the pairs taken in the order of their offsets, and the friction shares of the loaded pairs (the FMU's static_deflection)"
  input Real k[:](each unit="N/m") "Pair stiffness k_i";
  input Real e[size(k, 1)](each unit="m") "Profile deviation e_i";
  input Real sg[size(k, 1)](each unit="1") "sgn(s_i)";
  input Real ss[size(k, 1)](each unit="m") "sgn(s_i) s_i";
  input Real e_r(unit="m") "Runout";
  input Real N(unit="N") "Mesh force";
  output Real delta(unit="m") "Mesh deflection";
  output Real fa(unit="1") "Friction share sum w_i sgn(s_i), w_i = k_i d_i / sum k_i d_i of the loaded pairs";
  output Real fb(unit="m") "Friction arm share sum w_i sgn(s_i) s_i";
protected
  Integer n = size(k, 1);
  Integer rank "Pairs added up to pair j, in the order of the offsets (ties: slot order)";
  Integer best_rank;
  Real sk;
  Real ske;
  Real trial;
  Real next;
  Real F;
  Real A;
  Real B;
  Real d;
algorithm
  // The FMU adds the loaded pairs one by one, lowest offset first, and stops at the first whose trial root
  // (N + sum k_i o_i)/sum k_i of the pairs added so far lies at or below the next offset. Here each loaded pair j
  // is tried as the last one added (the pairs before it in that order and itself), and the trial with the fewest
  // pairs that passes is kept: the same root, without a sort (loops of fixed length only).
  delta := 0;
  best_rank := n + 1;
  for j in 1:n loop
    if k[j] > 0 then
      rank := 0;
      sk := 0;
      ske := 0;
      next := 1e300 "no further pair";
      for i in 1:n loop
        if k[i] > 0 then
          if e[i] < e[j] or (e[i] == e[j] and i <= j) then
            rank := rank + 1;
            sk := sk + k[i];
            ske := ske + k[i]*(e[i] + e_r);
          elseif e[i] + e_r < next then
            next := e[i] + e_r;
          end if;
        end if;
      end for;
      trial := (N + ske)/sk;
      if trial <= next and rank < best_rank then
        delta := trial;
        best_rank := rank;
      end if;
    end if;
  end for;
  F := 0;
  A := 0;
  B := 0;
  for i in 1:n loop
    d := delta - e[i] - e_r;
    if k[i] > 0 and d > 0 then
      F := F + k[i]*d;
      A := A + k[i]*d*sg[i];
      B := B + k[i]*d*ss[i];
    end if;
  end for;
  fa := if F > 0 then A/F else 0;
  fb := if F > 0 then B/F else 0;
end staticDeflection;
