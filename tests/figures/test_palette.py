"""Every policy is told apart by colour under normal vision and the three dichromacies, and by
dash and marker as well, so a grayscale print keeps them apart too."""

import itertools

import numpy as np
import pytest
from colorspacious import cspace_convert

from scaling_plane import POLICIES
from scaling_plane.figures import theme


def rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) / 255 for i in (1, 3, 5)])


def jab(colours: np.ndarray, cvd: str | None, severity: int = 100) -> np.ndarray:
    if cvd is not None:
        colours = np.clip(cspace_convert(colours, {"name": "sRGB1+CVD", "cvd_type": cvd, "severity": severity},
                                         "sRGB1"), 0, 1)
    return cspace_convert(colours, "sRGB1", "CAM02-UCS")


COLOURS = np.array([rgb(c) for c, _, _ in theme.POLICY_STYLES.values()])


def test_every_catalog_policy_has_a_style_of_its_own():
    assert set(theme.POLICY_STYLES) == set(POLICIES)
    assert len({c for c, _, _ in theme.POLICY_STYLES.values()}) == len(POLICIES)  # twelve colours
    assert len({m for _, _, m in theme.POLICY_STYLES.values()}) == len(POLICIES)  # twelve markers
    # dash and marker together tell every policy apart without colour (a grayscale print)
    assert len({(d, m) for _, d, m in theme.POLICY_STYLES.values()}) == len(POLICIES)


@pytest.mark.parametrize("cvd, severity", [(None, 0), ("deuteranomaly", 100), ("protanomaly", 100),
                                           ("tritanomaly", 100), ("deuteranomaly", 50), ("protanomaly", 50),
                                           ("tritanomaly", 50)])
def test_every_pair_of_policy_colours_stays_apart(cvd, severity):
    seen = jab(COLOURS, cvd, severity)
    names = list(theme.POLICY_STYLES)
    close = [(names[a], names[b], round(float(np.linalg.norm(seen[a] - seen[b])), 1))
             for a, b in itertools.combinations(range(len(names)), 2)
             if np.linalg.norm(seen[a] - seen[b]) < theme.MIN_CVD_DELTA_E]
    assert not close, f"closer than {theme.MIN_CVD_DELTA_E} in CAM02-UCS under {cvd or 'normal vision'}: {close}"


def test_the_threshold_tells_apart_the_pairs_that_used_to_share_a_colour():
    # the old palette: both optima pink, both lookaheads sky blue, HPA beside Horizontal-only's orange
    old = np.array([rgb(c) for c in ("#CC79A7", "#CC79A7", "#56B4E9", "#56B4E9", "#D55E00", "#E69F00")])
    d = jab(old, "deuteranomaly")
    assert np.linalg.norm(d[0] - d[1]) < theme.MIN_CVD_DELTA_E  # identical colours
    assert np.linalg.norm(d[4] - d[5]) < theme.MIN_CVD_DELTA_E  # vermillion and orange under deuteranopia


def test_colours_read_on_a_white_and_a_dark_background():
    lightness = jab(COLOURS, None)[:, 0]
    assert lightness.min() >= 35 and lightness.max() <= 80.5
