"""What users take from runs: transfer functions, the linear model, statistics and ride quality.

- :mod:`.harmonics`: first-harmonic (and higher) least-squares fits over whole periods;
- :mod:`.linear`: the linear frequency-domain model of the same craft;
- :mod:`.rao`: RAO sets from regular-wave time-domain runs;
- :mod:`.statistics`: irregular-sea spectra and statistics;
- :mod:`.iso2631`: ISO 2631-1 frequency weightings and dose values.
"""
