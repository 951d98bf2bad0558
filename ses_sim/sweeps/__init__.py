"""Parameter sensitivity studies: a study file, its cases on a local pool or a dask cluster, a
resumable Parquet store of one row per case, and the indices (SALib) with a report.

- :mod:`.study`: the study file, its parameters, outputs and design, the cases and their keys;
- :mod:`.runner`: running the cases and storing each row as it finishes;
- :mod:`.report`: sensitivity indices, plots and the Markdown summary.
"""
