"""cemg.cosim: the fixed-step FMI co-simulation master (:mod:`cemg.cosim.cosim_master`), its scenario
files (:mod:`cemg.cosim.scenario`), FMI unit conversion (:mod:`cemg.cosim.units`), SSP 1.0 archives
(:mod:`cemg.cosim.ssp`) and results files (:mod:`cemg.cosim.results`). It knows nothing of
gears or motors: it connects whatever FMUs a scenario names."""
