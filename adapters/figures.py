"""Figures of the adapters for ``foilcoeffs plot`` (entry point ``foilcoeffs.figures``).

Writes the rotor and describing-function figures: the 1-DOF resonance check
(linearised against MHB), the limit-cycle growth rate and simulated orbit,
the describing-function Nyquist plot, the rotor unbalance response by
rotor-level MHB beside linearisation and time integration, the whirl limit
cycles by autonomous MHB with their stability, and, when ROSS is
installed, a rotor unbalance response.
"""

from __future__ import annotations

import os

__all__ = ["write_figures"]


def write_figures(directory) -> list:
    """Write every adapter figure (PNG) into ``directory``; returns the paths."""
    os.makedirs(directory, exist_ok=True)
    from . import describing_figures, rotor_mhb_figures, ss_figures, whirl_hb_figures
    paths = list(ss_figures.write_figures(directory))
    paths += list(describing_figures.write_figures(directory))
    paths += list(rotor_mhb_figures.write_figures(directory))
    paths += list(whirl_hb_figures.write_figures(directory))
    from . import _ross_checks, ross_figures
    try:
        _ross_checks._ross()
    except ImportError as exc:
        import sys
        print(f"skipped the ROSS rotor figure: ROSS is not installed ({exc}); "
              f"pip install 'ross-rotordynamics==2.3.0' (from a source checkout: pip install '.[ross]') "
              f"to add it", file=sys.stderr)
        return paths
    paths += list(ross_figures.write_figures(directory))
    return paths
