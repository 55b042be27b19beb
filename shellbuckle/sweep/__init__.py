"""Parameter sweeps of critical pressures over a grid, on all cores or a Dask cluster, with nothing lost.

    shellbuckle sweep SPEC.toml --out results.csv [--resume] [--workers N]
                     [--scheduler tcp://HOST:PORT] [--chunk N] [--no-progress]
    python -m shellbuckle.sweep SPEC.toml --out results.csv ...

The grid is the Cartesian product of the axes of a TOML spec (docs/sweeps.md);
every point is one ``shellbuckle.api.pc_record`` call.  Each row of the output
carries the inputs, the accuracy setting, the flattened record, a status ("ok" or
the error of that point) and a stable point id (a hash of the inputs), and ends
with a CRC-32 of the row: rows are appended as whole lines with flush + fsync as
chunks complete, so a torn last line (a killed sweep) fails its CRC and is dropped
on ``--resume``, which recomputes only the points whose rows are missing.  When
all points are done the file is rewritten once, atomically, in grid order.
"""

from __future__ import annotations




from shellbuckle.sweep.rows import (  # noqa: F401 - re-exported
    ACCURACY_FIELDS, COLUMNS, HEADER, INPUT_COLUMNS, RECORD_COLUMNS, VOLATILE_COLUMNS, _BOOL_COLUMNS, _INT_COLUMNS,
    _STR_COLUMNS, _cell, _check_line, _encode, _flatten, _one_line, _plain, _reindex, _seal, _typed_column,
    render_row,
)
from shellbuckle.sweep.spec import (  # noqa: F401 - re-exported
    AXES, AXIS_DEFAULTS, BARRIER_MODELS, MAX_GRID_POINTS, MAX_SPEC_DEPTH, REQUIRED_AXES, TOP_KEYS, OutputMismatch,
    Point, SpecError, SweepError, SweepSpec, _axis_values, _is_number, _nesting_exceeds, _no_duplicates,
    _require_regular, load_spec,
)
from shellbuckle.sweep.journal import (  # noqa: F401 - re-exported
    ResultsFile, _fsync_dir, _Lock, _LOCK_FDS, _LOCKED_PATHS, _require_pyarrow, _unlink_quietly, parquet_bodies,
    write_parquet,
)
from shellbuckle.sweep.backends import (  # noqa: F401 - re-exported
    _FRESH, _chunks, _Dask, _default_workers, _noop, _Processes, _Serial, _set_pdeathsig, _watch_parent,
    _worker_init, compute_chunk, default_start_method,
)
from shellbuckle.sweep.driver import (  # noqa: F401 - re-exported
    _SCHEMES, SweepReport, _calibrate, _check_scheduler, load, run_sweep,
)
