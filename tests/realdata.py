"""Where the real CWRU recordings are (``../shared/data/cwru`` beside the repository), and a
mark for the tests that need them: they skip on a machine without the data."""

from pathlib import Path

import pytest

CWRU_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "cwru"
needs_cwru = pytest.mark.skipif(not (CWRU_DIR / "97.mat").is_file(),
                                reason=f"no CWRU recordings at {CWRU_DIR}")
