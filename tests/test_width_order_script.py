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


@pytest.fixture(scope="module")
def sized(tmp_path_factory):
    from brsbench.datasets.importer import import_recordings

    tmp = tmp_path_factory.mktemp("widths")
    rng = np.random.default_rng(3)
    rows = []
    for i, (cond, mm) in enumerate(RECORDINGS):
        for load in range(2):  # two recordings of each width
            n = 6 * 2048
            x = 0.3 * rng.standard_normal(n)
            hits = np.zeros(n)
            hits[::97] = 8.0 * mm
            tau = np.arange(60) / FS
            x += np.convolve(hits, np.exp(-tau / 0.001) * np.sin(2 * np.pi * 3000 * tau))[:n]
            name = f"r{i}_{load}.npz"
            np.savez(tmp / name, acc=x)
            rows.append(dict(path=name, variable="acc", sample_rate_hz=FS, rpm=1797.0,
                             bearing="6205", condition=cond, defect_mm=mm))
    pd.DataFrame(rows).to_csv(tmp / "t.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp), table=str(tmp / "t.csv"),
                      out_dir=str(tmp / "real"), channel="acc_y4", window=2048,
                      sample_rate_hz=FS, progress=False)
    return tmp


def test_every_statistic_is_read_with_its_bound(sized, capsys):
    mod = load_script("width_order")
    out = sized / "report" / "widths.md"
    assert mod.main([str(sized / "real"), "--out", str(out)]) == 0
    text = out.read_text()
    assert capsys.readouterr().out == text
    assert "48 windows (healthy 12, 0.1778mm 12, 0.3556mm 12, 0.5334mm 12)" in text
    rows = {m.group(1): m for m in re.finditer(
        r"^\| ([^|]+?) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([0-9.]+) \| "
        r"(rising|falling) \|$", text, re.M)}
    # the 28 feature statistics on the scaled windows and the level unscaled
    assert len(rows) == 29 and "rms, unscaled" in rows and "kurtosis" in rows
    assert "band 0 (0-375 Hz), share" in rows and "envelope line at fb" in rows
    level = rows["rms, unscaled"]
    medians = [float(level.group(k)) for k in (2, 3, 4, 5)]
    assert medians == sorted(medians)  # built to rise with the width
    assert float(level.group(6)) > 0.8 and float(level.group(7)) == 1.0
    assert level.group(8) == "rising"
    # scaled by its recording, the RMS no longer sizes anything
    assert float(rows["rms"].group(7)) < 0.6
    bounds = [float(m.group(7)) for m in rows.values()]
    assert bounds == sorted(bounds, reverse=True)  # the table is ranked by the bound
    assert re.search(r"^Best: .*, 1\.000 \(rising\)\. The physical readings: rms, unscaled "
                     r"1\.000", text, re.M)


def test_bad_input_is_refused_and_nothing_is_written(sized, capsys):
    mod = load_script("width_order")
    out = sized / "refused.md"
    assert mod.main([str(sized / "real"), "--channel", "3", "--out", str(out)]) == 2
    assert "--channel 3" in capsys.readouterr().err and not out.exists()
    assert mod.main([str(sized / "missing"), "--out", str(out)]) == 2
    assert not out.exists()
