"""cemg.modelica: the Modelica package ``CEMG`` (``modelica/CEMG``), shipped as data; its C table reader
(``CEMG/Resources/C-Sources/cemg_stiffness_table.c``) is also compiled into the GearPair FMU."""
