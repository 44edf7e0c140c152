"""3D validation against experiment: the Taylor bar of Wilkins & Guinan (1973) with Johnson-Cook copper."""

from __future__ import annotations

import pytest
from scenarios import example, run

from sphcore.analytic import WILKINS_GUINAN_COPPER, taylor_final_length


def test_wilkins_guinan_table_is_interpolated_between_the_measurements():
    for v, ratio in WILKINS_GUINAN_COPPER:
        assert taylor_final_length(v) == ratio
    assert taylor_final_length(0.5 * (89.0 + 123.0)) == pytest.approx(0.5 * (0.895 + 0.835), rel=1e-12)
    with pytest.raises(ValueError, match="outside"):
        taylor_final_length(250.0)


@pytest.mark.parametrize("speed", [89.0, 153.0])
def test_taylor_bar_final_length_is_within_3_percent_of_wilkins_guinan(tmp_path, speed):
    """examples/taylor_bar.json at 0.76 mm (10 particles across, 2480 in all) and t = 70 us, when the length has
    settled (it changes by under 0.2 % of L0 over the last 5 us; benchmarks/results/taylor_wilkins.json: by 0.11 %
    over 60-65 us at 89 m/s and 65-70 us at 153 m/s, and the ratio at 70 us is within 0.06 % of L0 of that at 85 us). Measured: +0.57 % at 89 m/s, +1.05 % at
    153 m/s; benchmarks/validation/taylor_wilkins.py has all six speeds and the finer spacings. The bound is the
    3 % the comparison with the experiment asks for."""
    sc = example("taylor_bar", time={"t_end": 7.0e-5}, output={"snapshot_interval": 5e-6})
    raw = sc.model_dump(mode="json")
    raw["bodies"][0]["velocity"] = [0.0, 0.0, -speed]
    sc = type(sc).model_validate(raw)
    res, rd = run(sc, tmp_path)
    assert res.status == "succeeded"
    ref = res.accuracy["reference_error"]
    print(f"Taylor bar {speed:g} m/s at {ref['time'] * 1e6:.0f} us: length error {ref['value']:+.4f}, change over the last 5 us {ref['length_change']:+.4f}")
    assert ref["kind"] == "taylor_bar_length" and ref["length_ratio_reference"] == taylor_final_length(speed)
    assert abs(ref["length_change"]) < 2e-3
    assert ref["value"] < 0.03
