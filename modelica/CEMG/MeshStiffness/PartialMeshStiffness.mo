within CEMG.MeshStiffness;
partial model PartialMeshStiffness
  "Interface of a mesh stiffness source: K, dK/dtheta_p and the friction shares at the pinion angle; per tooth-pair slot k_i, e_i and their shares where the table holds profile deviations"
  parameter String fileName = "" "Mesh stiffness table file (read by TableFile; ignored by Table)";
  parameter Integer Z_p = 19 "Number of pinion teeth (checked against the table header)";
  parameter Integer Z_g = 48 "Number of gear teeth (checked against the table header)";
  parameter Real module(unit="m") = 0.0032 "Module (checked against the table header)";
  parameter Real pressure_angle(unit="deg") = 20 "Pressure angle (checked against the table header)";
  parameter Real face_width(unit="m") = 0.016 "Face width (checked against the table header)";
  parameter Boolean split_at_kinks = true
    "A state event at every kink angle of the table (contact transitions, pitch point) where the source knows them";
  parameter Real k_mean(unit="N/m") "Mean mesh stiffness of the table";
  parameter Real crack_level(unit="%") "Crack level recorded in the table header";
  parameter Integer n_pairs(min=1) = 1 "Tooth-pair slots of the per-pair outputs k, dk, e, de, sg, ss";
  parameter Boolean deviations = false
    "The table holds profile deviations e_i that are not all 0 (a v2 table: a spall, a pitch error); CEMG.GearPair then takes the per-pair contact (docs/faults.md)";
  input Real theta_p(unit="rad") "Pinion angle (table angle)";
  output Real K(unit="N/m") "Mesh stiffness K(theta_p)";
  output Real dK(unit="N/(m.rad)") "dK/dtheta_p, the slope of the interpolated table";
  output Real a(unit="1") "Friction share sum k_i sgn(s_i) / sum k_i";
  output Real b(unit="m") "Friction arm share sum k_i sgn(s_i) s_i / sum k_i";
  output Real k[n_pairs](each unit="N/m") "Pair stiffness k_i of each slot (meaningful where deviations; TableFile gives 0 otherwise)";
  output Real dk[n_pairs](each unit="N/(m.rad)") "dk_i/dtheta_p, the slope of the interpolated column";
  output Real e[n_pairs](each unit="m") "Profile deviation e_i of each slot (the initial separation of its flanks)";
  output Real de[n_pairs](each unit="m/rad") "de_i/dtheta_p, the slope of the interpolated column";
  output Real sg[n_pairs](each unit="1") "Friction direction sgn(s_i) of each slot, interpolated";
  output Real ss[n_pairs](each unit="m") "Friction arm sgn(s_i) s_i of each slot, interpolated";
end PartialMeshStiffness;
