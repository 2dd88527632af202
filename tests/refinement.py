"""The refinement contract of the generator's options (docs/model.md section 7): tighter
tolerances and the fixed-step rk4 move what a test measures by under 1 %."""

import pytest

#: the refined integrators every option is checked under, against the defaults
REFINED = (dict(rtol=5e-9, atol_disp_m=5e-13, atol_vel_m_s=5e-10),
           dict(method="rk4", substeps=4))


def assert_refinement_within_one_percent(measure, base=None):
    """``measure(**integrator)`` returns a tuple of figures; under each refined integrator
    every figure stays within 1 % of its value at ``base`` (default: the default
    integrator)."""
    want = measure(**(base or {}))
    for refined in REFINED:
        got = measure(**refined)
        assert len(got) == len(want)
        for g, w in zip(got, want):
            assert g == pytest.approx(w, rel=0.01), refined
