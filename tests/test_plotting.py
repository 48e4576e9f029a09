"""`foilcoeffs plot` writes every figure as a real PNG (smoke test; the figures
themselves were inspected by eye, see the README)."""

import subprocess
import sys

import pytest

pytest.importorskip("matplotlib")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_plot_command_writes_pngs(tmp_path):
    r = subprocess.run([sys.executable, "-m", "foilcoeffs", "plot", "--out", str(tmp_path)],
                       capture_output=True, timeout=600)
    assert r.returncode == 0, r.stderr.decode()
    written = [p for p in r.stdout.decode().split() if p.endswith(".png")]
    names = {p.rsplit("/", 1)[-1] for p in written}
    for expected in ("hysteresis.png", "fig6_sweep_vs_mhb.png", "fig8_static_load.png",
                     "fig12_coefficients.png", "coefficient_maps.png", "arclength.png"):
        assert expected in names
    for p in written:
        with open(p, "rb") as fh:
            head = fh.read(8)
        assert head == PNG_MAGIC, p
