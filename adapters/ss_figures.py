"""Figures of the state-space adapter (matplotlib, imported only here).

:func:`write_figures` writes three PNGs into a folder:

* ``ss_resonance_1dof.png``: Swanson's 15 kg mass on one bump (100 N
  static, 10 N dynamic): every self-consistent equivalent-linear amplitude
  against frequency, with the direct multi-harmonic balance on top when
  foilcoeffs provides it (Swanson 2006, Fig. 6 system);
* ``ss_limitcycle_growth.png``: equivalent-linear growth rate against whirl
  radius for several cross-coupled stiffnesses, zero crossings marked;
* ``ss_limitcycle_orbit.png``: whirl radius of the nonlinear time
  simulation against time, with the predicted limit-cycle radius;
* ``ss_rotor_unbalance.png``: unbalance response of a rigid 15 kg rotor on
  two rings of nominal bumps, by self-consistent equivalent linearisation
  (no ROSS needed), for several unbalances.
"""

from __future__ import annotations

import pathlib

import numpy as np

from foilcoeffs import BumpModel, stick_amplitude

from . import limitcycle, resonance, rotor, whirl

__all__ = ["write_figures", "plot_swanson_resonance", "plot_growth", "plot_orbit",
           "plot_limitcycle_validation", "plot_rotor_unbalance"]


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_swanson_resonance(path, *, model: BumpModel | None = None, mass_kg: float = 15.0,
                           static_load_n: float = 100.0, dynamic_load_n: float = 10.0, omega=None):
    """PNG of the 1-DOF response: self-consistent linearisation and, if available, direct MHB.

    Parameters
    ----------
    path : str or path-like
        PNG file written.
    model : BumpModel, optional
        Default :meth:`BumpModel.swanson2006`.
    mass_kg : float
        Mass (kg).
    static_load_n : float
        Static force (N).
    dynamic_load_n : float
        Harmonic force amplitude (N).
    omega : array_like, optional
        Frequencies (rad/s); default 50-900 rad/s, 171 points.

    Returns
    -------
    path
    """
    plt = _pyplot()
    model = model or BumpModel.swanson2006()
    w = np.linspace(50.0, 900.0, 171) if omega is None else np.asarray(omega, dtype=float)
    lin = resonance.single_bump_response(model, mass_kg, static_load_n, dynamic_load_n, w,
                                         nonlinear=False)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    s = lin.solutions
    ax.plot(s.omega, s.amplitude * 1e6, ".", ms=3, label="self-consistent equivalent linearisation")
    mhb = resonance.mhb_frequency_response()
    if mhb is not None:
        df = mhb(model, mass_kg, static_load_n, dynamic_load_n, w)
        ax.plot(df.omega, df.amplitude * 1e6, "-", lw=1.2, label="direct MHB (4 harmonics)")
    ax.axhline(float(stick_amplitude(model, static_load_n)) * 1e6, color="0.6", ls=":", lw=1,
               label="stick amplitude")
    for wj in lin.jump_omegas:
        ax.axvline(wj, color="r", lw=0.5, alpha=0.4)
    ax.set_xlabel("excitation frequency (rad/s)")
    ax.set_ylabel("amplitude, half peak-to-peak (um)")
    ax.set_title(f"{mass_kg:g} kg on one bump, {static_load_n:g} N static, {dynamic_load_n:g} N dynamic")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_growth(predictions: dict, path):
    """Growth rate against whirl radius, one curve per label, crossings marked.

    Parameters
    ----------
    predictions : dict
        Label -> :class:`~foilcoeffs.adapters.limitcycle.LimitCyclePrediction`.
    path : str or path-like
        PNG file written.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for label, p in predictions.items():
        line, = ax.semilogx(p.curve.radius_m * 1e6, p.curve.growth_rate, label=label)
        for c in p.crossings:
            ax.plot(c["radius_m"] * 1e6, 0.0, "o" if c["stable"] else "x", color=line.get_color(),
                    mfc="none")
    ax.axhline(0.0, color="k", lw=0.7)
    ax.set_xlabel("whirl radius = bump amplitude r (um)")
    ax.set_ylabel("growth rate (1/s)")
    ax.set_title("Equivalent-linear growth rate (o stable limit cycle, x unstable)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_orbit(runs: dict, path):
    """Simulated whirl radius against time with the predicted limit-cycle radius.

    Parameters
    ----------
    runs : dict
        Label -> (:class:`~foilcoeffs.adapters.whirl.WhirlSimulation`,
        :class:`~foilcoeffs.adapters.limitcycle.LimitCyclePrediction`).
    path : str or path-like
        PNG file written.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for label, (sim, pred) in runs.items():
        line, = ax.plot(sim.time_s, sim.radius_m[:, 0] * 1e6, lw=0.8, label=f"{label}: time simulation")
        if np.isfinite(pred.radius_m):
            ax.axhline(pred.radius_m * 1e6, ls="--", color=line.get_color(), lw=1.2,
                       label=f"{label}: predicted {pred.radius_m * 1e6:.2f} um")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("journal whirl radius (um)")
    ax.set_title("Whirl growth to the limit cycle (bearing A, rigid rotor)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_limitcycle_validation(directory, *, model: BumpModel | None = None,
                               k_xy_values=(1.0e6, 2.0e6, 3.0e6), duration_s: float = 0.3):
    """Growth-rate and orbit PNGs for :func:`~foilcoeffs.adapters.limitcycle.validation_rotor`.

    Parameters
    ----------
    directory : path-like
        Output folder.
    model : BumpModel, optional
        Bump parameters.
    k_xy_values : sequence of float
        Cross-coupled stiffness per bearing (N/m).
    duration_s : float
        Simulated time per case (s).

    Returns
    -------
    list of pathlib.Path
    """
    out = pathlib.Path(directory)
    preds, runs = {}, {}
    for kxy in k_xy_values:
        rotor = limitcycle.validation_rotor(kxy, model=model)
        pred = limitcycle.predict_limit_cycle(rotor)
        label = f"k_xy = {kxy / 1e6:g} MN/m"
        preds[label] = pred
        ring = rotor.supports[0]
        sim = whirl.simulate_whirl(rotor, duration_s, initial_radius_m=0.5 * ring.stick_radius_m,
                                        record_every=2)
        runs[label] = (sim, pred)
    return [plot_growth(preds, out / "ss_limitcycle_growth.png"),
            plot_orbit(runs, out / "ss_limitcycle_orbit.png")]


def plot_rotor_unbalance(path, *, model: BumpModel | None = None, disk_mass_kg: float = 15.0,
                         static_load_n: float = 100.0, unbalances_kg_m=(2e-5, 5e-5, 1e-4), omega=None):
    """PNG of a rigid rotor's self-consistent unbalance response on bump rings.

    Parameters
    ----------
    path : str or path-like
        Output PNG.
    model : BumpModel, optional
        Bump parameters (default :meth:`BumpModel.swanson2006`).
    disk_mass_kg : float
        Rotor mass (kg).
    static_load_n : float
        Preload of every bump (N).
    unbalances_kg_m : sequence of float
        Unbalances ``m e`` (kg*m).
    omega : array_like, optional
        Rotor speeds (rad/s); default 100-2500 rad/s.
    """
    plt = _pyplot()
    model = model or BumpModel.swanson2006()
    jr = rotor.jeffcott_rotor(disk_mass_kg)
    rings = [rotor.BumpRing(jr.support_dofs[b], model, static_load_n, 4, name=b) for b in ("A", "B")]
    rot = jr.supported(rings)
    w = np.linspace(100.0, 2500.0, 241) if omega is None else np.asarray(omega, dtype=float)
    grid = resonance.amplitude_grid(model, static_load_n)
    fig, ax = plt.subplots(figsize=(7, 4))
    for me in unbalances_kg_m:
        r = resonance.self_consistent_response(
            rot, lambda wi, me=me: resonance.unbalance_force(rot, ("x", "y"), me, wi), w, grid)
        ax.plot(r.sweep.omega, r.sweep.amplitude_max * 1e6, label=f"unbalance {me * 1e6:g} g mm")
    ax.axhline(float(stick_amplitude(model, static_load_n)) * 1e6, color="0.5", ls=":", lw=1,
               label="bump stick amplitude")
    ax.set(xlabel="rotor speed (rad/s) = synchronous excitation", ylabel="journal orbit radius (um)",
           title=f"Rigid {disk_mass_kg:g} kg rotor on two 4-bump rings ({static_load_n:g} N preload)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return pathlib.Path(path)


def write_figures(directory, *, model: BumpModel | None = None) -> list:
    """Write ``ss_resonance_1dof.png``, ``ss_limitcycle_growth.png``, ``ss_limitcycle_orbit.png``
    and ``ss_rotor_unbalance.png``.

    Parameters
    ----------
    directory : str or path-like
        Output folder (created if missing).
    model : BumpModel, optional
        Bump parameters (default :meth:`BumpModel.swanson2006`).

    Returns
    -------
    list of pathlib.Path
        Files written.
    """
    out = pathlib.Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    model = model or BumpModel.swanson2006()
    return [pathlib.Path(plot_swanson_resonance(out / "ss_resonance_1dof.png", model=model)),
            *plot_limitcycle_validation(out, model=model),
            plot_rotor_unbalance(out / "ss_rotor_unbalance.png", model=model)]
