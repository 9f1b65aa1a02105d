"""cemg.study: the layer that knows what is being studied: cases (crack level, load, supply) and the
scenarios and stiffness tables they produce (:mod:`cemg.study.case`), the shipped scenarios, the
reference study and its report, and the default job of ``cemg run``."""
