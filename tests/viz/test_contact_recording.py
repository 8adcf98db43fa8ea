"""The contact recording's magnified tool path (`kernel_drake.viz.contact.magnified_path_W`): the
deviation across the surface normal magnified, the depth along it kept."""

import numpy as np

from kernel_drake.viz.contact import magnified_path_W


def test_the_deviation_across_the_normal_is_magnified_and_the_depth_kept():
    normal = np.array([0.0, 0.0, 2.0])  # not unit: normalized
    commanded = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0]])
    measured = commanded + np.array([[1e-4, -2e-4, -3e-3], [0.0, 1e-4, -4e-3]])
    drawn_commanded, drawn_measured = magnified_path_W(measured, commanded, normal, 100.0)
    np.testing.assert_allclose(drawn_commanded, [[0.0, 0.0, -3e-3], [0.01, 0.0, -4e-3]], atol=1e-15)
    np.testing.assert_allclose(drawn_measured, [[0.01, -0.02, -3e-3], [0.01, 0.01, -4e-3]], atol=1e-15)
