"""Are the bifurcation sweep's sections the simulator's own motion, sampled once per
revolution, and does it classify speeds whose motion the default rotor is known to have?"""

import numpy as np
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

from brsbench.cli.bifurcation import main as bifurcation_main
from brsbench.generator import simulate
from brsbench.analysis.bifurcation import (classify, motion_ranges, poincare_sections,
                                            speed_grid, write_bifurcation)


def test_sections_are_the_simulated_record_at_whole_revolutions():
    s = poincare_sections(speeds={"start_rpm": 6000.0, "stop_rpm": 30000.0, "n": 2},
                          revolutions=16, settle_revolutions=0, settle_s=0.2,
                          lyapunov_revolutions=0, progress=False)
    assert s.section.shape == (2, 2, 16) and s.channels == ("disp_x4", "disp_y4")
    # 6000 rpm = 10 ms per revolution = 256 samples at 25.6 kHz, recorded without decimation
    sim = simulate(speed_rpm=6000.0, defect_mm=0.15, duration_s=0.16, settle_s=0.2,
                   oversample=1, channels=["disp_x4", "disp_y4"])
    ref = sim.signals[:, ::256].astype(np.float64)
    # float32 storage of the record (~3e-13 m here); the section restarts the integration at
    # the settled state, which moves it by far less than that
    np.testing.assert_allclose(s.section[0], ref, rtol=0, atol=2e-12)
    np.testing.assert_allclose(s.orbit_ptp[0], np.ptp(sim.signals, axis=1), rtol=0.05)
    assert np.all(np.isnan(s.lyapunov))


def test_known_speeds_of_the_default_rotor():
    # 13,000 rpm lies in the chaotic band found by the convergence scan (README); 30,000 rpm is
    # a large synchronous orbit; 6000 rpm is the defect- and ball-pass-modulated response
    s = poincare_sections(speeds={"start_rpm": 6000.0, "stop_rpm": 30000.0, "n": 3},
                          revolutions=60, lyapunov_revolutions=40, progress=False)
    assert list(s.speeds_rpm) == [6000.0, 18000.0, 30000.0]
    motions = classify(s)
    by_speed = dict(zip(s.speeds_rpm, motions))
    assert by_speed[30000.0].kind == "period-1"
    assert by_speed[6000.0].kind == "quasi-periodic"
    assert by_speed[6000.0].lyapunov < -0.1  # nearby trajectories converge
    chaos = poincare_sections(speeds={"start_rpm": 13000.0, "stop_rpm": 13000.0, "n": 1},
                              revolutions=60, lyapunov_revolutions=40, progress=False)
    m = classify(chaos)[0]
    assert m.kind == "chaotic" and m.lyapunov > 0.1


def test_thread_count_does_not_change_the_sections():
    kw = dict(speeds={"start_rpm": 8000.0, "stop_rpm": 40000.0, "n": 3}, revolutions=16,
              lyapunov_revolutions=5, progress=False)
    a = poincare_sections(n_threads=1, **kw)
    b = poincare_sections(n_threads=2, batch_size=2, **kw)
    np.testing.assert_array_equal(a.section, b.section)
    np.testing.assert_array_equal(a.lyapunov, b.lyapunov)


def test_outputs_and_command(tmp_path, capsys):
    out = tmp_path / "bif"
    bifurcation_main([f"out_dir={out}", "speeds.start_rpm=20000", "speeds.stop_rpm=40000",
                      "speeds.n=3", "revolutions=20", "lyapunov_revolutions=5",
                      "progress=false"])
    printed = capsys.readouterr().out
    assert "| speeds (rpm) | motion |" in printed and "period-1" in printed
    sections = pq.read_table(out / "sections.parquet")
    assert sections.num_rows == 3 * 20
    assert sections.column_names == ["speed_rpm", "revolution", "disp_x4", "disp_y4"]
    motion = pacsv.read_csv(out / "motion.csv").to_pydict()
    assert motion["speed_rpm"] == [20000.0, 30000.0, 40000.0]
    assert set(motion["motion"]) <= {"period-1", "period-n", "quasi-periodic", "chaotic"}
    assert (out / "bifurcation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "speeds" in (out / "config.yaml").read_text()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left


def test_motion_ranges():
    assert motion_ranges([1, 2, 3, 4], ["a", "a", "b", "a"]) == [
        (1.0, 2.0, "a"), (3.0, 3.0, "b"), (4.0, 4.0, "a")]


@pytest.mark.parametrize("overrides, key", [
    ({"speeds": {"n": 0}}, "speeds.n"),
    ({"speeds": {"start_rpm": 5000.0, "stop_rpm": 1000.0}}, "speeds.stop_rpm"),
    ({"channels": ["acc_x4"]}, "channels[0]"),
    ({"revolutions": 3}, "revolutions"),
    ({"lyapunov_d0_m": 1e-3}, "lyapunov_d0_m"),
    ({"defect_mm": 9.0}, "speeds[0] defect_mm"),
    ({"speedz": 3}, "speedz"),
])
def test_bad_input_names_the_key(overrides, key):
    with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
        poincare_sections(progress=False, **overrides)


def test_out_dir_is_required():
    with pytest.raises(ValueError, match="out_dir"):
        write_bifurcation(speeds={"n": 1})


def test_speed_grid_includes_both_ends():
    np.testing.assert_array_equal(speed_grid(1000.0, 50000.0, 50), np.arange(1, 51) * 1000.0)


def test_rk4_gives_the_same_sections():
    kw = dict(speeds={"start_rpm": 30000.0, "stop_rpm": 30000.0, "n": 1}, revolutions=16,
              lyapunov_revolutions=3, progress=False)
    a = poincare_sections(**kw)
    b = poincare_sections(integrator={"method": "rk4", "substeps": 2}, **kw)
    # RK4 at the dataset's step (1/204,800 s) against dopri5 at rtol 1e-8
    np.testing.assert_allclose(b.section, a.section, rtol=0, atol=1e-5 * a.orbit_ptp.max())
    assert b.lyapunov[0] == pytest.approx(a.lyapunov[0], abs=0.02)


@pytest.mark.slow
def test_the_coarse_default_grid():
    # the README's coarse setting: every 1,000 rpm, 200 revolutions
    s = poincare_sections(speeds={"n": 50}, revolutions=200, progress=False)
    by = {int(r): m for r, m in zip(s.speeds_rpm, classify(s))}
    assert all(by[r].kind == "quasi-periodic" and by[r].lyapunov < -0.05
               for r in range(1000, 11001, 1000))
    assert {by[r].kind for r in (12000, 13000, 14000)} == {"chaotic"}
    assert all(by[r].kind == "period-1" for r in range(23000, 50001, 1000))
    assert any(by[r].kind == "period-n" for r in range(18000, 23000, 1000))
