"""FEM cross-check: compare a gridfold run with a reference solution of the same scene.

``gridfold compare DIR REFERENCE [--tau T] [--out FOLDER] [--rtol R] [--field NAME=REFNAME]``

REFERENCE is one of

- a mesh file meshio reads (VTU, XDMF, VTK, ...; an XDMF time series or a ParaView ``.pvd``
  collection gives the step nearest ``--tau``) with the displacement as point data (named
  ``displacement``, ``u``, ``U`` or ``disp``; 2 or 3 components) and, if present, the growth
  and stress fields ``G_r``, ``G_t``, ``sigma_rr``, ``sigma_tt``, ``sigma_rt`` (gridfold's
  names and conventions: stresses in units of μ_f along the material directions) as point or
  cell data (``--field sigma_rr=S_yy`` maps other names). The points may be the reference or
  the deformed configuration (``points - displacement``); ``--points auto`` picks the one
  whose bounding box matches gridfold's reference domain;
- a CSV file of the deformed surface profile: columns ``x`` and ``y`` (or the first two
  columns), ordered along the surface.

Everything is interpolated onto gridfold's reference configuration: point data linearly on
the reference's own cells (triangles, quads split in two; a Delaunay triangulation of the
points if the file has none), cell data as the value of the reference cell containing the
point; the displacement at gridfold's nodes, the other fields at gridfold's cell centres. A
surface profile is sampled where the outward normals through gridfold's deformed surface nodes
cross it. The report (printed, and written as ``compare.csv`` / ``compare.json`` with the
overlay plot ``overlay.png`` into ``--out``, default ``DIR/compare/``) gives the wavelength
and fold amplitude of both (:func:`gridfold.analysis.folds.measure_folds`), and the L2
(area-weighted root mean square) and max differences of the surface profile and of every field
both have, with the L2 difference relative to the field's scale; a row *agrees* when that
relative difference is at most ``--rtol`` (default 0.05). Exit code 0 when every row agrees,
1 when one differs, 2 for a usage error.

The package: :mod:`~gridfold.compare.reference` (reading), :mod:`~gridfold.compare.interpolate`
and :mod:`~gridfold.compare.comparison` (computing), :mod:`~gridfold.compare.rows` (the
report's rows), :mod:`~gridfold.compare.plots` and :mod:`~gridfold.compare.report` (outputs);
the command line is :mod:`gridfold.cli.compare`.
"""

from .comparison import CELL_FIELDS, compare_run
from .interpolate import locate
from .plots import plot_overlay
from .reference import DISPLACEMENT_NAMES, CompareError, Reference, load_reference
from .report import write_report
from .rows import Comparison, Row

__all__ = [
    "CELL_FIELDS",
    "DISPLACEMENT_NAMES",
    "CompareError",
    "Comparison",
    "Reference",
    "Row",
    "compare_run",
    "load_reference",
    "locate",
    "plot_overlay",
    "write_report",
]
