"""dataset=cwru_fe: the cwru preset with the ball defect in the fan-end 6203 and the sensor on
the fan-end housing; at a handful of simulations it generates, labels the 6203's lines, and
its envelope spectrum holds the 6203's ball-defect family, not the 6205's."""

import numpy as np
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import pyarrow.parquet as pq

from brsbench.analysis.realism import ENVELOPE_BAND_HZ
from brsbench.analysis.spectra import envelope_spectrum
from brsbench.datasets import load_windows
from brsbench.config import register_configs
from brsbench.datasets.write import write_dataset
from brsbench.generator import characteristic_frequencies, get_bearing


def _family(bearing: str, rpm: float) -> np.ndarray:
    """The ball-defect line and its cage sidebands, fb + k fc for |k| <= 3."""
    f = characteristic_frequencies(get_bearing(bearing), rpm)
    return f["fb"] + np.arange(-3, 4) * f["fc"]


def test_cwru_fe_generates_with_the_6203_s_lines(tmp_path):
    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        cfg = compose(config_name="generate", overrides=[
            "dataset=cwru_fe", f"out_dir={tmp_path / 'fe'}", "progress=false", "stats=false",
            "shard.count=1", "sweep.n_draws=1", "sweep.defect_mm=[0.0,0.5334]",
            # the widest contact share and a quiet background, so that the line shows
            "randomize=[]", "defect_model.contact_share=1.0",
            "measurement.background_rms=0.05"])
    write_dataset(OmegaConf.to_container(cfg, resolve=True))
    x, lab = load_windows(str(tmp_path / "fe"))
    t = lab.to_pandas()
    shard = next((tmp_path / "fe" / "data").glob("*.parquet"))
    assert "acc_yh2" in pq.read_schema(shard).names and x.shape[1] == 1
    assert set(t.defect_bearing) == {"front"} and set(t.front_bearing) == {"6203"}
    rpm = float(t.speed_rpm.iloc[0])
    want = characteristic_frequencies(get_bearing("6203"), rpm)
    np.testing.assert_allclose(t.fb_hz, want["fb"])
    np.testing.assert_allclose(t.fc_hz, want["fc"])
    faulty = t[t.defect_mm > 0].sort_values("window_index")
    sig = np.concatenate(x[faulty.index.to_numpy(), 0]).astype(np.float64)
    f, env = envelope_spectrum(sig, 12000.0, ENVELOPE_BAND_HZ)
    band = (f > 60.0) & (f < 300.0)
    top = f[band][np.argsort(env[band])[::-1][:5]]
    assert env[band].max() > 20 * np.median(env[band])
    actual = float(faulty.speed_actual_rpm.iloc[0])
    tol = 2.5 * (f[1] - f[0])  # two and a half bins
    near = [np.abs(_family(b, actual)[:, None] - top).min(axis=0) < tol for b in ("6203", "6205")]
    assert near[0].all(), (top, _family("6203", actual))
    assert not near[1].all(), (top, _family("6205", actual))
