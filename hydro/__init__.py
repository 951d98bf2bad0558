"""Linear hydrodynamics of SES side hulls; knows nothing of cushions, seals or the time loop.

Modules, one concept each (docs/model.md, Subsystems):

* :mod:`ses_sim.hydro.dataset` — the data model (xarray, named dims, e^{+iωt}), Capytaine
  2.x/3.x conversion, validation, NetCDF I/O;
* :mod:`ses_sim.hydro.wamit` — WAMIT ``.1``/``.3``/``.hst`` reader;
* :mod:`ses_sim.hydro.mesh` — box and Wigley demi-hull meshes, lids, twin hulls, resolution report;
* :mod:`ses_sim.hydro.geometry` — hull section tables and their buoyancy at any sinkage, trim and wave;
* :mod:`ses_sim.hydro.hydrostatics` — exact buoyancy stiffness of a mesh;
* :mod:`ses_sim.hydro.cushion_modes` — generalized modes of the water inside an air cushion (the
  air-cushion supported barge, frequency domain);
* :mod:`ses_sim.hydro.bem` — the Capytaine runner; :mod:`ses_sim.hydro.cache` — its result cache;
* :mod:`ses_sim.hydro.kernels` — retardation kernels and the Ogilvie checks;
* :mod:`ses_sim.hydro.forward_speed` — Salvesen–Tuck–Faltinsen speed terms, A∞/B∞/C∞ split;
* :mod:`ses_sim.hydro.state_space` — state-space realisations of the radiation memory, fitted by
  :mod:`ses_sim.hydro.vector_fitting` (vector fitting, ERA) and checked by
  :mod:`ses_sim.hydro.passivity`;
* :mod:`ses_sim.hydro.quality` — kernel quality report, irregular-frequency detection;
* :mod:`ses_sim.hydro.plots` — the inspection figure.

Nothing is imported here, so that a run that only reads a shipped NetCDF file does not
pay for importing Capytaine.
"""
