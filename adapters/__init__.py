"""Integrations of foilcoeffs with outside libraries (python-control, ROSS).

Installed as ``foilcoeffs.adapters``: ``pyproject.toml`` maps the source
folder ``adapters/`` onto that name, so it cannot collide with an unrelated
top-level package called ``adapters``; in the source tree
``foilcoeffs/adapters`` is a symlink to this folder, so the same import path
works uninstalled.  The adapters use only the public API of
:mod:`foilcoeffs`; the core never imports them (``foilcoeffs plot`` finds
:func:`foilcoeffs.adapters.figures.write_figures` through the
``foilcoeffs.figures`` entry-point group).

Modules: :mod:`~foilcoeffs.adapters.statespace`, ``rotor``, ``supports``,
``resonance``, ``limitcycle``, ``whirl`` (python-control state space), ``rotor_mhb`` and
``resonance_check`` (rotor-level multi-harmonic balance, every bump nonlinear),
:mod:`~foilcoeffs.adapters.describing` (describing function),
:mod:`~foilcoeffs.adapters.ross_bearing` and ``ross_table`` (ROSS),
:mod:`~foilcoeffs.adapters.modal` (frequency-consistent modes; state space
and ROSS), ``campbell`` (Campbell diagrams, critical speeds), :mod:`~foilcoeffs.adapters.forced`
(amplitude-consistent unbalance response per bump station), ``figures``.
"""
