within CEMG.MeshStiffness;
class ExternalTable
  "A mesh stiffness table file read once and checked against the geometry (external C object, the FMU's reader; a v2 table keeps its profile deviations)"
  extends ExternalObject;

  impure function constructor "Read and check the table file"
    input String fileName "Table file: a path, or several candidates separated by ';' (the first that exists)";
    input Integer Z_p "Number of pinion teeth";
    input Integer Z_g "Number of gear teeth";
    input Real module(unit="m") "Module";
    input Real pressure_angle(unit="deg") "Pressure angle";
    input Real face_width(unit="m") "Face width";
    output ExternalTable table;
  external "C" table = cemg_stiffness_pairs_open(fileName, Z_p, Z_g, module, pressure_angle, face_width)
    annotation (IncludeDirectory="modelica://CEMG/Resources/C-Sources",
                Include="#include \"cemg_stiffness_pairs.c\"");
  end constructor;

  impure function destructor "Free the table"
    input ExternalTable table;
  external "C" cemg_stiffness_table_close(table)
    annotation (IncludeDirectory="modelica://CEMG/Resources/C-Sources",
                Include="#include \"cemg_stiffness_table.c\"");
  end destructor;
end ExternalTable;
