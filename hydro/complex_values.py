"""Complex values in NetCDF the way Capytaine stores them: split along a ``complex`` dimension."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import xarray as xr


def split_complex(ds: xr.Dataset) -> xr.Dataset:
    """Each complex variable as real and imaginary parts along a ``complex`` dim (``re``, ``im``)."""
    import xarray as xr

    # one Dataset built at once: assigning the variables one by one re-aligns the whole set
    # each time (0.7 s for an RAO set's 600 variables, against 2 ms)
    variables = {}
    for name in ds.data_vars:
        var = ds.variables[name]
        variables[name] = (xr.Variable(("complex", *var.dims), np.stack([var.values.real, var.values.imag]),
                                       var.attrs) if np.iscomplexobj(var.values) else var)
    out = xr.Dataset(variables, coords=ds.coords, attrs=ds.attrs)
    if any("complex" in v.dims for v in variables.values()):
        out = out.assign_coords(complex=("complex", ["re", "im"]))
    return out


def merge_complex(ds: xr.Dataset) -> xr.Dataset:
    """The inverse of :func:`split_complex`."""
    import xarray as xr

    if "complex" not in ds.dims:
        return ds
    variables = {}
    re, im = (list(ds.complex.values).index(part) for part in ("re", "im"))
    for name in ds.data_vars:
        var = ds.variables[name]
        if "complex" in var.dims:
            parts = var.transpose("complex", ...)
            variables[name] = xr.Variable(parts.dims[1:], parts.values[re] + 1j * parts.values[im], var.attrs)
        else:
            variables[name] = var
    return xr.Dataset(variables, coords=ds.drop_vars("complex").coords, attrs=ds.attrs)
