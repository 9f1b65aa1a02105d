"""cemg.study: the layer that knows what is being studied: cases (crack level, load, supply) and the
scenarios and stiffness tables they produce (:mod:`cemg.study.case`), the shipped scenarios, the
sweep engine on Dask (:mod:`cemg.study.sweep`, its spec :mod:`cemg.study.sweep_spec`, the artefact cache
:mod:`cemg.study.cache`, the labelled data set :mod:`cemg.study.dataset`, the report
:mod:`cemg.study.sweep_report`), the reference study (one shipped sweep spec) and its report, and the
default job of ``cemg run``."""
