"""The vessel's side-hull geometry: its section table, made once per hull and process.

:mod:`ses_sim.hydro.geometry` holds the physics (tables, buoyancy); this module turns
a vessel's ``[hull]`` section into a table, reading a mesh file where the hull is
one, and checks a mesh hull against the cushion as the config checks the others.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .config import HullExtent, Vessel, check_hull_fits, extent_from_config
from .errors import ConfigError
from .hydro.geometry import SectionTable, box_table, mesh_table, sections_table, wigley_table
from .paths import content_sha256

#: formats Capytaine reads itself; every other suffix goes to meshio
CAPYTAINE_FORMATS = {".gdf", ".pnl", ".hst", ".mar", ".nem", ".msh_nemoh", ".rad", ".tec"}

#: section tables made in this process: (hull config, wet deck, mesh file and its stamp) -> table
_TABLES: dict[tuple, SectionTable] = {}


def read_hull_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) [m] and faces (triangles or quads, as vertex indices) of a mesh file.

    Capytaine's own formats (GDF, NEMOH, HST, PNL) through Capytaine, the rest (STL,
    OBJ, MSH, VTK, PLY, ...) through meshio. Raises :class:`ConfigError` (one line).
    """
    path = Path(path)
    where = f"hull.mesh_file: {path}"
    if not path.is_file():
        raise ConfigError(f"{where} not found: give the path of the hull's mesh, relative to the vessel TOML")
    try:
        if path.suffix.lower() in CAPYTAINE_FORMATS:
            try:
                import capytaine as cpt
            except ImportError:
                raise ConfigError(f"{where}: reading {path.suffix} files needs Capytaine: "
                                  "pip install 'ses-sim[bem]', or convert the mesh to STL") from None
            mesh = cpt.load_mesh(str(path)).merged()
            vertices, faces = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)
        else:
            import meshio

            with warnings.catch_warnings():
                # meshio's STL reader first tries the file as binary, which overflows on an ASCII file
                warnings.simplefilter("ignore", RuntimeWarning)
                m = meshio.read(str(path))
            blocks = [c.data for c in m.cells if c.type in ("triangle", "quad")]
            if not blocks:
                raise ValueError("it holds no triangles or quads")
            quads = [np.column_stack([b, b[:, -1]]) if b.shape[1] == 3 else b for b in blocks]
            vertices, faces = np.asarray(m.points, dtype=float)[:, :3], np.concatenate(quads)
    except ConfigError:
        raise
    except Exception as err:  # noqa: BLE001  (any reader's failure on a bad file is the user's to fix)
        raise ConfigError(f"{where} is not a readable mesh ({str(err).splitlines()[0] if str(err) else type(err).__name__}): "
                          "give a mesh in a format Capytaine or meshio reads (STL, GDF, OBJ, MSH, ...)") from None
    if vertices.size == 0 or not np.all(np.isfinite(vertices)):
        raise ConfigError(f"{where}: the mesh has no vertices, or non-finite ones")
    # merge coincident vertices: STL stores each triangle's corners separately
    vertices, inverse = np.unique(np.round(vertices, 9), axis=0, return_inverse=True)
    return vertices, inverse.reshape(-1)[faces]


def _level_spacing(vessel: Vessel, height_m: float) -> float:
    h = vessel.hull
    if h.level_spacing_m is not None:
        return h.level_spacing_m
    return h.draft_m / 20.0 if h.draft_m is not None else height_m / 40.0


def geometry_sha256(vessel: Vessel) -> str:
    """SHA-256 of the hull geometry the vessel file only names: its mesh file's content ("" for a hull the
    TOML describes in full), for the keys of what is made from the geometry (the equilibrium, the hull
    coefficients kept on disk)."""
    if vessel.hull.kind != "mesh" or vessel.mesh_path() is None or not vessel.mesh_path().is_file():
        return ""
    return content_sha256(vessel.mesh_path())


def section_table(vessel: Vessel) -> SectionTable:
    """The section table of the vessel's side hulls (both hulls: ``n_hulls`` 2); made once per hull."""
    h = vessel.hull
    # a mesh file changed on disk (other modification time or size) is read again, as the hydro
    # file is (ses_sim.hull.read_hull_data); its content is not re-hashed at every call (the
    # equilibrium calls this at every trial)
    mesh_stamp = ()
    if h.kind == "mesh" and vessel.mesh_path().is_file():
        st = vessel.mesh_path().stat()
        mesh_stamp = (str(vessel.mesh_path().resolve()), st.st_mtime_ns, st.st_size)
    key = (h.model_dump_json(), vessel.cushion.wet_deck_height_m, str(vessel.mesh_path()), mesh_stamp)
    if key not in _TABLES:
        _TABLES[key] = _make_table(vessel)
    return _TABLES[key]


def _make_table(vessel: Vessel) -> SectionTable:
    h = vessel.hull
    if h.kind in ("box", "wigley"):
        top = h.top_m if h.top_m is not None else vessel.cushion.wet_deck_height_m
        if h.kind == "box":
            return box_table(h.length_m, h.beam_m, h.draft_m, h.x_aft_m, top, h.stations)
        return wigley_table(h.length_m, h.beam_m, h.draft_m, h.x_aft_m, top, h.stations, _level_spacing(vessel, 0.0))
    if h.kind == "sections":
        t = h.sections
        return sections_table(t.x_m, t.z_m, t.half_breadth_m, h.stations,
                              _level_spacing(vessel, t.z_m[-1] - t.z_m[0]))
    vertices, faces = read_hull_mesh(vessel.mesh_path())
    height = float(np.ptp(vertices[:, 2]))
    try:
        table = mesh_table(vertices, faces, h.stations, _level_spacing(vessel, height),
                           source=f"hull.mesh_file: {vessel.mesh_path()}")
    except ValueError as err:
        raise ConfigError(str(err)) from None
    try:
        check_hull_fits(vessel, extent_of_table(table))
    except ValueError as err:
        raise ConfigError(f"{vessel.name}: {err}") from None
    return table


def extent_of_table(table: SectionTable) -> HullExtent:
    return HullExtent(table.x_aft_m, table.x_fwd_m, -float(table.z_m[0]), float(np.max(table.breadth_m)))


def hull_extent(vessel: Vessel) -> HullExtent:
    """Ends, keel depth and largest beam of one side hull, for any hull kind."""
    extent = extent_from_config(vessel.hull)
    return extent if extent is not None else extent_of_table(section_table(vessel))
