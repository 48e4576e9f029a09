"""Figure of the whirl limit cycles by autonomous MHB: which mode the flexible rotor settles on.

:func:`write_figures` writes ``whirl_hb_branches.png`` for
``limitcycle.validation_rotor(1e6, shaft_stiffness_n_per_m=2e7,
journal_mass_kg=1.0)``: per candidate mode, the cross-coupling factor
``lam(A)`` that sustains a cycle of journal amplitude ``A`` (left) and its
whirl frequency (right), by 8-harmonic MHB.  The rotor's cycles are the
crossings ``lam = 1``: filled markers stable (Floquet), open unstable.
"""

from __future__ import annotations

import pathlib

from . import limitcycle, whirl_hb

__all__ = ["write_figures", "plot_whirl_branches"]

#: Mode names of the default figure's rotor (candidates sorted by frequency).
_NAMES = {0: "disk mode", 1: "journals out of phase", 2: "journals in phase"}


def plot_whirl_branches(path, rotor=None, cycles=None):
    """Plot ``lam(A)`` and ``w(A)`` per candidate mode with the cycles' stability; returns ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        PNG to write.
    rotor : SupportedRotor, optional
        Default: the flexible validation rotor (k_xy = 1 MN/m).
    cycles : WhirlCycles, optional
        From :func:`.whirl_hb.limit_cycles` (computed if not given).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = _NAMES if rotor is None else {}
    rotor = rotor or limitcycle.validation_rotor(1.0e6, shaft_stiffness_n_per_m=2.0e7,
                                                 journal_mass_kg=1.0)
    out = cycles or whirl_hb.limit_cycles(rotor)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    for i, br in enumerate(out.branches):
        ok = br.converged
        label = names.get(i, f"mode {i}") + f" ({out.candidates_rad_s[i]:.0f} rad/s)"
        ln, = a1.semilogx(br.amplitude[ok] * 1e6, br.lam[ok], "-", label=label)
        a2.semilogx(br.amplitude[ok] * 1e6, br.omega[ok], "-", color=ln.get_color())
        for c in out.cycles:
            if c.mode != i:
                continue
            ref = rotor.dof_names[br.reference_dof]
            x = c.amplitude_m[ref] * 1e6
            kw = dict(color=ln.get_color(), ms=8, mfc=ln.get_color() if c.stable else "white")
            a1.plot(x, c.lam, "o", **kw)
            a2.plot(x, c.whirl_rad_s, "o", **kw)
    a1.axhline(1.0, color="k", lw=0.8, ls="--")
    a1.set_xlabel("journal amplitude A (um)")
    a1.set_ylabel("cross-coupling factor lam(A) sustaining the cycle (-)")
    a1.set_title("cycles of the rotor: lam = 1 (filled: stable)")
    a2.set_xlabel("journal amplitude A (um)")
    a2.set_ylabel("whirl frequency (rad/s)")
    a2.set_title("whirl frequency along each branch")
    a1.legend(loc="upper right", fontsize=8)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle("Flexible Jeffcott rotor on two 4-bump rings, k_xy = 1 MN/m: 8-harmonic MHB"
                 if names else f"{rotor.name}: autonomous MHB")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_figures(directory) -> list:
    """Write ``whirl_hb_branches.png`` into ``directory``; returns the paths."""
    d = pathlib.Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    return [pathlib.Path(plot_whirl_branches(d / "whirl_hb_branches.png"))]
