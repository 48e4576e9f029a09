"""Integrations of foilcoeffs with outside libraries (python-control, ROSS).

Installed as ``foilcoeffs.adapters`` (the folder ``adapters/`` of the source
tree is mapped onto that name in ``pyproject.toml``), so it cannot collide
with an unrelated top-level package called ``adapters``.  The adapters use
only the public API of :mod:`foilcoeffs`; the core never imports them.
"""
