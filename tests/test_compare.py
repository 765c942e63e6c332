"""piga-fmu compare: the check that a refactoring left every output bit for bit."""
import argparse

import numpy as np

from piga_fmu import DEFAULT_FMU, compare


def args(**kw):
    return argparse.Namespace(before=DEFAULT_FMU, after=DEFAULT_FMU, only="fig6,extra_sine",
                              quick=True, scenarios=compare.SCENARIOS, **kw)


def test_an_fmu_is_bit_identical_to_itself(capsys):
    assert compare.run(args()) == 0
    assert "all bit-identical" in capsys.readouterr().out


def test_one_ulp_anywhere_is_a_difference(monkeypatch, capsys):
    """The second FMU's alpha one ulp off at one communication point of one curve."""
    real, calls = compare.curve_outputs, []

    def nudged(fmu, fig, curve):
        out = real(fmu, fig, curve)
        calls.append(fig["id"])
        if len(calls) == 4:  # the after-FMU of the second curve of fig6
            out["alpha"] = out["alpha"].copy()
            out["alpha"][100] = np.nextafter(out["alpha"][100], np.inf)
        return out

    monkeypatch.setattr(compare, "curve_outputs", nudged)
    rows = compare.compare(DEFAULT_FMU, DEFAULT_FMU, compare.load_figures(
        compare.SCENARIOS, ["fig6"], quick=True))
    (fig_id, curves, n, identical, worst), = rows
    assert (fig_id, curves, n) == ("fig6", 7, 70)
    assert not identical and 0 < worst < 1e-12
    monkeypatch.setattr(compare, "curve_outputs", real)
    assert compare.run(args()) == 0  # and without the nudge, no difference
