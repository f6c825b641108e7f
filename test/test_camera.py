"""Camera model against the paper's tables (SPEC section 1)."""

import math

import pytest

from mission_manager.core.mission.camera import Camera, formation_coverage_length
from mission_manager.errors import InvalidCamera, InvalidQuality


@pytest.mark.parametrize(
    ("coverage", "per_agent", "gsd_mm", "altitude"),
    [(800.0, 114.29, 59.52, 148.86), (500.0, 71.43, 37.20, 93.04), (300.0, 42.86, 22.32, 55.82)],
)
def test_reproduces_paper_surveillance_table(camera, coverage, per_agent, gsd_mm, altitude):
    l_i = coverage / 7
    assert round(l_i, 2) == pytest.approx(per_agent, abs=0.01)
    assert round(camera.gsd(l_i) * 1000, 2) == pytest.approx(gsd_mm, abs=0.01)
    assert round(camera.altitude(l_i), 2) == pytest.approx(altitude, abs=0.01)


@pytest.mark.parametrize(("l_insp", "per_agent", "gsd_mm"), [(135.0, 27.00, 14.06), (270.0, 54.00, 28.13)])
def test_reproduces_paper_inspection_values(camera, l_insp, per_agent, gsd_mm):
    l_i = l_insp / 5
    assert l_i == pytest.approx(per_agent, abs=0.01)
    assert round(camera.gsd(l_i) * 1000, 2) == pytest.approx(gsd_mm, abs=0.01)


def test_footprint_closed_form(camera):
    h = 100.0
    assert camera.coverage_length(h) == pytest.approx(2 * h * math.tan(math.radians(21.0)))
    assert camera.footprint_width(camera.coverage_length(h)) == pytest.approx(2 * h * math.tan(0.21))
    assert camera.altitude(camera.coverage_length(h)) == pytest.approx(h)


def test_quality_as_gsd_or_length_agree(camera):
    from_gsd = formation_coverage_length(camera, 7, gsd=500.0 / 7 / 1920)
    assert from_gsd == pytest.approx(500.0)
    assert formation_coverage_length(camera, 7, coverage_length=500.0) == 500.0


@pytest.mark.parametrize(
    ("length", "gsd", "fleet"),
    [(0.0, 0.0, 7), (500.0, 0.03, 7), (-1.0, 0.0, 7), (float("nan"), 0.0, 7), (500.0, 0.0, 0), (0.0, float("inf"), 7)],
)
def test_bad_quality_is_rejected_with_reason(camera, length, gsd, fleet):
    with pytest.raises(InvalidQuality, match=r"fleet\.size|quality\."):
        formation_coverage_length(camera, fleet, length, gsd)


@pytest.mark.parametrize(
    "kwargs",
    [{"horizontal_fov": 0.0}, {"vertical_fov": math.pi}, {"image_width_px": 0}, {"horizontal_fov": float("nan")}],
)
def test_bad_camera_is_rejected(kwargs):
    with pytest.raises(InvalidCamera, match="camera"):
        Camera(**kwargs)
