"""The methods on realistic hardware (`kernel_drake.experiments.methods_hardware`): a short comparison on the
study engine, 2 draws, the push's first 0.3 s."""

import numpy as np
import pytest

from kernel_drake.experiments import methods_hardware
from kernel_drake.studies.runner import cluster_client

LOOPBACK = "127.0.0.1:0"


pytestmark = pytest.mark.slow  # ~11 s: 27 short runs on a 2-worker cluster


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    with cluster_client(workers=2, dashboard_address=LOOPBACK) as client:
        return methods_hardware.compare(draws=2, duration_s=0.8, out_dir=tmp_path_factory.mktemp("mh"), client=client,
                                        log=lambda *_: None)  # fmt: skip


def test_every_method_and_push_has_its_ideal_and_realistic_errors(result):
    rows = result["rows"]
    assert {(r["method"], r["push"]) for r in rows} == {
        (m, p) for m in methods_hardware.CHOSEN for p in methods_hardware.PUSHES
    }
    for r in rows:
        assert r["realistic_draws_ok"] == 2, r
        for kind in ("ideal", "realistic_median"):
            run, push = r[f"run_{kind}_rad"], r[f"push_{kind}_rad"]
            assert 0 < push <= run, f"{r['method']} {r['push']}: the push's max {push} beyond the run's {run}"
        assert r["run_realistic_p05_rad"] <= r["run_realistic_median_rad"] <= r["run_realistic_p95_rad"]
        if r["method"] != methods_hardware.methods.PAPER_METHOD:  # friction holds the joints as the kernel starts
            assert r["run_realistic_median_rad"] > r["run_ideal_rad"], r
    for kind in methods_hardware.KINDS:
        for ranks in result["ranking"][kind].values():
            assert sorted(ranks["ideal"]) == sorted(ranks["realistic"]) == sorted(methods_hardware.CHOSEN)
            # Without feedback the paper's method drifts most, on ideal and on realistic hardware alike.
            assert ranks["ideal"][-1] == ranks["realistic"][-1] == methods_hardware.methods.PAPER_METHOD, ranks
    text = methods_hardware.markdown(result)
    assert text.count("\n| ") >= 9 + 2 * 3 and "ideal ranking" in text
    assert np.isfinite([r["push_realistic_p95_rad"] for r in rows]).all()
