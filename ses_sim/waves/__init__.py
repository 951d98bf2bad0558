"""Long-crested head-sea waves and the precomputed wave terms of a run.

Conventions (docs/model.md, Conventions and Waves): body frame, x forward, moving
with the craft at speed ``U``, origin at the centre of gravity; waves travel
towards −x, ``ζ(x, t) = r(t) Σ_j a_j cos(ω_ej t + k_j x + ε_j)``,
``ω_ej = ω_j + k_j U``, with a start-up ramp ``r(t)`` (stated in full in
:mod:`ses_sim.waves.table`).

Submodules (imports point one way: spectra ← components ← table)
-----------------------------------------------------------------
:mod:`ses_sim.waves.spectra`
    Pierson–Moskowitz and JONSWAP spectra (:func:`pierson_moskowitz_spectrum`,
    :func:`jonswap_spectrum`, :func:`spectrum_function`), spectral moments and
    Tz, :func:`spectrum_statistics`, :func:`energy_share_below` and the default
    frequency range of an irregular sea (:func:`default_frequency_range`).
:mod:`ses_sim.waves.components`
    :class:`WaveComponents`, the dispersion relation (:func:`wavenumber`),
    :func:`encounter_frequency`, the seas :func:`calm`, :func:`regular` and
    :func:`irregular` (sampling a spectrum), :func:`sea_statistics`, and a sea's
    log record (:func:`sea_record`, :func:`sea_from_record`).
:mod:`ses_sim.waves.table`
    Evaluation: the ramp, :func:`elevation_grid`, :func:`elevation`, and the
    run's :class:`WaveTable` (:func:`wave_table`, :func:`column_coefficients`,
    the numba phasor sums, ``PHASOR_GROUP``, ``CHUNK_STEP_MULTIPLE``).

Every public name of the submodules is re-exported here: use
``from ses_sim.waves import X`` or ``waves.X``.
"""

from .components import (G_STANDARD, UNIFORM_GRID_MAX_COMPONENTS, UNIFORM_GRID_MIN_COMPONENTS, WaveComponents,
                         calm, encounter_frequency, irregular, regular, sea_from_record, sea_record, sea_statistics,
                         wavenumber)
from .spectra import (M2_TAIL_FRACTION, SPECTRUM_CUTOFF_FRACTION, default_frequency_range, energy_share_below,
                      jonswap_spectrum, pierson_moskowitz_spectrum, spectral_moments, spectrum_function,
                      spectrum_statistics, zero_crossing_period)
from .table import (CHUNK_STEP_MULTIPLE, PHASOR_GROUP, WaveTable, column_coefficients, elevation, elevation_grid, ramp,
                    wave_table)

__all__ = [
    # spectra
    "SPECTRUM_CUTOFF_FRACTION", "M2_TAIL_FRACTION", "pierson_moskowitz_spectrum", "jonswap_spectrum",
    "spectrum_function", "energy_share_below", "spectral_moments", "zero_crossing_period", "spectrum_statistics",
    "default_frequency_range",
    # components
    "G_STANDARD", "UNIFORM_GRID_MAX_COMPONENTS", "UNIFORM_GRID_MIN_COMPONENTS", "WaveComponents", "wavenumber",
    "encounter_frequency", "sea_record", "sea_from_record", "calm", "regular", "sea_statistics", "irregular",
    # table
    "PHASOR_GROUP", "CHUNK_STEP_MULTIPLE", "ramp", "elevation_grid", "elevation", "WaveTable", "column_coefficients",
    "wave_table",
]
