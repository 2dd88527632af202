"""A recording to read: which file, which variable, its labels, and the reader.

``read_signal`` reads one recording's samples in m/s^2 from a .mat, .npz, .csv or .parquet
file, refusing anything it cannot read as one finite signal in one line that names the file.
The importer (``brsbench.datasets.importer``) and the CWRU table (``brsbench.datasets.cwru``)
both use it; it imports neither, so the arrows go one way (importer -> cwru -> recording).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from brsbench.errors import UserError

_FORMATS = (".mat", ".npz", ".csv", ".parquet")


@dataclass(frozen=True)
class Source:
    """One recording to import."""

    recording: int
    path: str
    variable: str
    sample_rate_hz: float
    rpm: float
    bearing: str
    condition: str
    defect_mm: float
    load_hp: int = -1
    scale: float = 1.0  # to m/s^2
    # where the rotor's bearings are, where known: ``bearing`` is the defective one (whose
    # characteristic frequencies the labels carry), at node 4 (``defect_bearing`` rear, the
    # default) or node 2 (front); ``front_bearing`` and ``rear_bearing`` name the bearing at
    # node 2 and node 4, "" where unknown (or, at the defect's node, ``bearing`` itself)
    front_bearing: str = ""
    defect_bearing: str = "rear"
    rear_bearing: str = ""


# --------------------------------------------------------------------------- reading a file


def _file_error(path: str, what: str, err: BaseException, fix: str) -> UserError:
    detail = " ".join(str(err).split()) or type(err).__name__
    return UserError(f"{path}: cannot be read as {what} ({type(err).__name__}: {detail}); "
                     f"{fix}")


def check_file(src: Source) -> None:
    """A readable format and an existing file, before anything is read."""
    path = src.path
    ext = os.path.splitext(path)[1].lower()
    if ext not in _FORMATS:
        raise UserError(f"{path}: unknown format {ext!r}; give a {', '.join(_FORMATS)} file")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file (recording {src.recording}); check "
                                "src_dir and the table's path")


def _no_variable(path: str, variable: str, keys) -> UserError:
    return UserError(f"{path}: no variable {variable!r} (it has {sorted(keys)}); name one of "
                     "them")


def _arrow_column(path: str, table: pa.Table, variable: str) -> np.ndarray:
    if variable not in table.column_names:
        raise _no_variable(path, variable, table.column_names)
    col = table.column(variable)
    if not (pa.types.is_integer(col.type) or pa.types.is_floating(col.type)):
        sample = next((v for v in col.to_pylist() if not _is_number(v)), None)
        raise UserError(f"{path}: column {variable!r} holds {col.type} values (such as "
                        f"{sample!r}), not numbers; give a column of samples, one number a "
                        "row")
    return col.to_numpy()


def _is_number(v: Any) -> bool:
    try:
        float(v)
        return True
    except (TypeError, ValueError):
        return False


def _load_variable(src: Source) -> np.ndarray:
    """The variable's array as the file stores it, or an error naming the file."""
    path, var = src.path, src.variable
    ext = os.path.splitext(path)[1].lower()
    if ext == ".mat":
        from scipy.io import loadmat

        try:
            data = loadmat(path)
        except Exception as err:  # scipy raises many types for a damaged or foreign file
            raise _file_error(path, "a MATLAB .mat file (v4 to v7.2)", err,
                              "the file is damaged or not a .mat file; save it again "
                              "(MATLAB v7.3 files: save with -v7)") from None
        keys = [k for k in data if not k.startswith("__")]
        if var not in keys:
            raise _no_variable(path, var, keys)
        return np.asarray(data[var])
    if ext == ".npz":
        try:
            archive = np.load(path, allow_pickle=False)
        except Exception as err:  # a pickle, a damaged zip, not an archive at all
            raise _file_error(path, "a numpy .npz archive", err,
                              "the file is damaged or not an .npz archive; save it with "
                              "numpy.savez") from None
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise UserError(f"{path}: a single .npy array, not an .npz archive of named "
                            "arrays; save it with numpy.savez(path, <variable>=x)")
        with archive:
            if var not in archive.files:
                raise _no_variable(path, var, archive.files)
            try:
                return np.asarray(archive[var])
            except Exception as err:  # an object array (needs pickle), a damaged member
                raise _file_error(path, f"an .npz archive with a numeric {var!r}", err,
                                  "store the samples as a numeric array (object arrays are "
                                  "read only through pickle, which could run code)") from None
    try:
        if ext == ".csv":
            import pyarrow.csv as pacsv

            table = pacsv.read_csv(path)
        else:
            table = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError) as err:
        raise _file_error(path, f"a {ext[1:].upper()} table", err,
                          "the file is damaged or of another format") from None
    return _arrow_column(path, table, var)


def float32_checked(path: str, variable: str, x: np.ndarray, after: str) -> np.ndarray:
    """``x`` as the float32 the dataset stores, refused if a sample becomes non-finite."""
    with np.errstate(over="ignore", invalid="ignore"):
        x32 = x.astype(np.float32)
    bad = ~np.isfinite(x32)
    if bad.any():
        big = float(np.max(np.abs(x[np.isfinite(x)]), initial=0.0))
        raise UserError(f"{path}: {variable} has {int(bad.sum())} of {x.size} samples beyond "
                        f"float32's range (|x| up to {big:.3g} m/s^2 {after}), which the "
                        "dataset stores as float32; check scale (the factor to m/s^2) and "
                        "the file")
    return x32


def read_signal(src: Source) -> np.ndarray:
    """The recording's samples in m/s^2 (float64), or an error naming the file: a 1-D
    variable, or a 2-D one with a single column or row, of finite numbers that stay finite
    once scaled and stored as float32."""
    check_file(src)
    path, var = src.path, src.variable
    a = _load_variable(src)
    if a.dtype.kind not in "iuf":
        raise UserError(f"{path}: {var} holds {a.dtype} values (dtype kind {a.dtype.kind!r}), "
                        "not real numbers; store the samples as a numeric array")
    if not (a.ndim == 1 or (a.ndim == 2 and 1 in a.shape)):
        raise UserError(
            f"{path}: {var} has shape {a.shape}; the importer reads one signal per variable "
            "(1-D, or 2-D with one column or row), never interleaves channels: store the "
            f"channel you mean as its own variable (e.g. {var}_0 = {var}[:, 0]) and list it "
            "on its own row")
    if a.size == 0:
        raise UserError(f"{path}: {var} holds no sample; name the variable of the recording")
    if a.size == 1:  # a file's scalar beside its signal (CWRU's XNNNRPM, a rate, a gain)
        raise UserError(f"{path}: {var} holds one value ({a.ravel()[0]:g}), not a signal; name "
                        "the variable of the recording's samples")
    with np.errstate(over="ignore", invalid="ignore"):
        x = a.astype(np.float64).ravel() * src.scale
    bad = ~np.isfinite(x)
    if bad.any():
        raw_ok = np.isfinite(a.astype(np.float64)).all()
        why = (f"after scale={src.scale:g}; check scale" if raw_ok else "the file is damaged")
        raise UserError(f"{path}: {var} has non-finite samples ({int(bad.sum())} of "
                        f"{x.size}, the first at sample {int(np.argmax(bad))}); {why}")
    float32_checked(path, var, x, f"after scale={src.scale:g}")
    return x
