"""cemg.cosim: the fixed-step FMI co-simulation master (:mod:`cemg.cosim.cosim_master`), its scenario
files (:mod:`cemg.cosim.scenario`) and results files (:mod:`cemg.cosim.results`). It knows nothing of
gears or motors: it connects whatever FMUs a scenario names."""
