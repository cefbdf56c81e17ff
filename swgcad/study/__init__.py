"""Design studies (issue 16): sweeps (a grid, a Latin hypercube, a list), the catalogue preset
(size classes × ratios, each cell optimized and rated) and the tolerance Monte Carlo, each design
an independent task on Dask distributed (an embedded LocalCluster by default, or a running
scheduler), the results one Parquet row per design that a rerun resumes.

May import: ``swgcad.optimize``, ``swgcad.check``, ``swgcad.strength``, ``swgcad.manufacture``,
``swgcad.analysis``, ``swgcad.meshing``, ``swgcad.geometry`` and the base modules; dask,
distributed, pyarrow and scipy lazily, inside functions.  Not ``swgcad.io`` (the same rank: the
heat maps are drawn there from plain arrays) and not the CAD kernel.
"""

from .catalogue import CATALOGUE_METRICS, catalogue_grids, catalogue_study, write_cells
from .runner import StudyResult, connect, run_study
from .spec import COMPUTE, METHODS, TASK_DEFAULTS, Job, Study, catalogue_gear, load_study, study_from_dict
from .table import TABLE_NAME, read_rows
from .tasks import RUN_COLUMNS, run_job

__all__ = [
    "COMPUTE",
    "METHODS",
    "TASK_DEFAULTS",
    "Study",
    "Job",
    "load_study",
    "study_from_dict",
    "catalogue_gear",
    "catalogue_study",
    "catalogue_grids",
    "write_cells",
    "CATALOGUE_METRICS",
    "run_study",
    "connect",
    "StudyResult",
    "run_job",
    "read_rows",
    "RUN_COLUMNS",
    "TABLE_NAME",
]
