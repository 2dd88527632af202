"""scripts/width_order.py: each statistic's order with the width and its ordered-cut bound on
an import (docs/model.md section 25)."""

import re

import numpy as np
import pandas as pd
import pytest

from scriptload import load_script

FS = 12000.0
#: (condition, width mm, impacts a second): the impacts' strength grows with the width, so the
#: level rises in the classes' order and the unscaled RMS sizes the recordings whole
RECORDINGS = [("healthy", 0.0), ("ball", 0.1778), ("ball", 0.3556), ("ball", 0.5334)]


def _import(tmp, name, strength, widths=RECORDINGS):
    """An import of two recordings of each (condition, width), their impacts ``strength``
    (a function of the width) strong."""
    from brsbench.datasets.importer import import_recordings

    rng = np.random.default_rng(3)
    rows = []
    for i, (cond, mm) in enumerate(widths):
        for load in range(2):
            n = 6 * 2048
            x = 0.3 * rng.standard_normal(n)
            hits = np.zeros(n)
            hits[::97] = strength(mm)
            tau = np.arange(60) / FS
            x += np.convolve(hits, np.exp(-tau / 0.001) * np.sin(2 * np.pi * 3000 * tau))[:n]
            file = f"{name}{i}_{load}.npz"
            np.savez(tmp / file, acc=x)
            rows.append(dict(path=file, variable="acc", sample_rate_hz=FS, rpm=1797.0,
                             bearing="6205", condition=cond, defect_mm=mm))
    pd.DataFrame(rows).to_csv(tmp / f"{name}.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp), table=str(tmp / f"{name}.csv"),
                      out_dir=str(tmp / name), channel="acc_y4", window=2048,
                      sample_rate_hz=FS, progress=False)


@pytest.fixture(scope="module")
def sized(tmp_path_factory):
    """``real``: the impacts grow with the width; ``falls``: a healthy recording quiet, the
    impacts strongest at the narrowest width and weakest at the widest (read as the second
    set, ``--synthetic``); ``noball``: no healthy recording."""
    tmp = tmp_path_factory.mktemp("widths")
    _import(tmp, "real", lambda mm: 8.0 * mm)
    _import(tmp, "falls", lambda mm: 0.0 if mm == 0 else 8.0 * (0.7 - mm))
    _import(tmp, "noball", lambda mm: 8.0 * mm, widths=RECORDINGS[1:])
    return tmp


ROW = re.compile(r"^\| ([^|]+?) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| "
                 r"([0-9.]+) \| (rising|falling) \| ([0-9.]+) \| ([^|]+) \|$", re.M)


def _rows(section):
    return {m.group(1): m for m in ROW.finditer(section)}


def test_every_statistic_is_read_with_its_bounds(sized, capsys):
    mod = load_script("width_order")
    out = sized / "report" / "widths.md"
    assert mod.main([str(sized / "real"), "--synthetic", str(sized / "falls"),
                     "--out", str(out)]) == 0
    text = out.read_text()
    assert capsys.readouterr().out == text
    first, second = text.split(f"## `{sized / 'falls'}`")
    assert "48 windows (healthy 12, 0.1778mm 12, 0.3556mm 12, 0.5334mm 12)" in first
    rows = _rows(first)
    # the 28 feature statistics on the scaled windows and the level unscaled
    assert len(rows) == 29 and "rms, unscaled" in rows and "kurtosis" in rows
    assert "band 0 (0-375 Hz), share" in rows and "envelope line at fb" in rows
    level = rows["rms, unscaled"]
    medians = [float(level.group(k)) for k in (2, 3, 4, 5)]
    assert medians == sorted(medians)  # built to rise with the width
    assert float(level.group(6)) > 0.8 and float(level.group(7)) == 1.0
    assert level.group(8) == "rising" and float(level.group(9)) == 1.0
    assert level.group(10) == "healthy < 0.1778mm < 0.3556mm < 0.5334mm"
    # scaled by its recording, the RMS no longer sizes anything
    assert float(rows["rms"].group(7)) < 0.6
    bounds = [float(m.group(7)) for m in rows.values()]
    assert bounds == sorted(bounds, reverse=True)  # the table is ranked by the bound
    assert all(float(m.group(9)) >= float(m.group(7)) for m in rows.values())
    assert re.search(r"^Best in the classes' order: .*, 1\.000 \(rising\); in any order: "
                     r".*, 1\.000 .*The physical readings, in the classes' order and in any: "
                     r"rms, unscaled 1\.000 and 1\.000", first, re.M)
    # the second set: the faults' level falls with the width, healthy the quietest, so the
    # classes' order holds it only in part and another order parts it whole
    level = _rows(second)["rms, unscaled"]
    assert float(level.group(6)) < -0.8
    assert float(level.group(7)) < 1.0 and float(level.group(9)) == 1.0
    assert level.group(10) == "healthy < 0.5334mm < 0.3556mm < 0.1778mm"


def test_the_order_column_says_which_way_the_statistic_runs():
    from brsbench.analysis.widths import width_orders

    mod = load_script("width_order")
    c = np.repeat(np.arange(3), 4)
    names = ["healthy", "a", "b"]
    rows = width_orders({"down": -c.astype(float), "up": c + 0.0}, c, c * 0.2, names,
                        any_order=True)
    lines = {r.split(" | ")[0]: r for r in mod.table(rows, names).splitlines()[2:]}
    assert "| 1.000 | falling | 1.000 | b < a < healthy |" in lines["| down"]
    assert "| 1.000 | rising | 1.000 | healthy < a < b |" in lines["| up"]


def test_bad_input_is_refused_and_nothing_is_written(sized, capsys):
    mod = load_script("width_order")
    out = sized / "refused.md"
    assert mod.main([str(sized / "real"), "--channel", "1", "--out", str(out)]) == 2
    assert "--channel 1" in capsys.readouterr().err and not out.exists()
    assert mod.main([str(sized / "missing"), "--out", str(out)]) == 2
    assert not out.exists()
    assert mod.main([str(sized / "noball"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no window of the size classes ['healthy']" in err and not out.exists()
