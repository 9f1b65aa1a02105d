"""cemg.analysis: noise, VMD, TSA, chaotic features, envelope spectra and gear condition indicators.

Modules (each usable alone): :mod:`cemg.analysis.loader` (results files), :mod:`cemg.analysis.noise` (awgn),
:mod:`cemg.analysis.vmd`, :mod:`cemg.analysis.tsa`, :mod:`cemg.analysis.chaos` (LE, CD), :mod:`cemg.analysis.indicators`,
:mod:`cemg.analysis.envelope`, :mod:`cemg.analysis.pipeline` (the whole chain, one table row per VMD mode).
Importing the package does not import them; import what you use, e.g. ``from analysis.vmd import vmd``.
"""
