"""One owner of rounding to a resolution: numpy and the compiled (Drake) quantiser agree."""

import numpy as np

from kernel_drake.systems.hardware.quantisation import Resolution, quantiser, resolution_or_none


def test_the_compiled_quantiser_rounds_as_numpy_and_leaves_zero_steps_alone():
    resolution = Resolution([0.05, 0.0, 1 / 8])
    system = quantiser(resolution)
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(4)
    for y in rng.uniform(-3.0, 3.0, size=(200, 3)):
        system.get_input_port().FixValue(context, y)
        compiled = system.get_output_port().Eval(context)
        np.testing.assert_allclose(compiled, resolution.quantise(y), rtol=0, atol=1e-12, err_msg=f"y = {y}")
        assert compiled[1] == y[1], "a step of 0 leaves the component as it is"
        assert abs(compiled[0] - y[0]) <= 0.025 + 1e-12 and abs(compiled[2] - y[2]) <= 1 / 16 + 1e-12
    np.testing.assert_allclose(resolution.quantise(np.array([0.074, 7.0, 0.19])), [0.05, 7.0, 0.25])
    assert resolution_or_none([]) is None
