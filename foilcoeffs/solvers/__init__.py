"""Layer 2, the solvers: alternating frequency/time (AFT) evaluation and its
exact Jacobian, harmonic balance (Eq. 5-9), its truncation estimate and
harmonics="auto", continuation, starting guesses, the
paper-style baseline, and time integration; at rotor level, the multi-DOF
MHB with its sweeps, folds and Floquet stability, and the autonomous
(self-excited) MHB of whirl limit cycles.

May import the base modules and :mod:`foilcoeffs.model`; never the tables, the
application or the adapters.
"""
