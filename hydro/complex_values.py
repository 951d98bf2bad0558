"""Complex values in NetCDF the way Capytaine stores them: split along a ``complex`` dimension."""

from __future__ import annotations

import numpy as np
import xarray as xr


def split_complex(ds: xr.Dataset) -> xr.Dataset:
    """Each complex variable as real and imaginary parts along a ``complex`` dim (``re``, ``im``)."""
    out = ds.copy()
    for name in list(out.data_vars):
        da = out[name]
        if np.iscomplexobj(da.values):
            out[name] = xr.concat([da.real, da.imag], dim="complex").assign_attrs(da.attrs)
    if any("complex" in out[n].dims for n in out.data_vars):
        out = out.assign_coords(complex=("complex", ["re", "im"]))
    return out


def merge_complex(ds: xr.Dataset) -> xr.Dataset:
    """The inverse of :func:`split_complex`."""
    if "complex" not in ds.dims:
        return ds
    out = ds.copy()
    for name in list(out.data_vars):
        da = out[name]
        if "complex" in da.dims:
            out[name] = (da.sel(complex="re") + 1j * da.sel(complex="im")).assign_attrs(da.attrs)
    return out.drop_vars("complex")
