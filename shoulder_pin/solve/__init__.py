"""Muscle recruitment for any problem ``A F = b``, ``lower <= F <= upper``: no shoulder inside.

The only room that imports PIQP. Modules: :mod:`~shoulder_pin.solve.problem` (the problem type,
:class:`~shoulder_pin.solve.problem.Status`, the options), :mod:`~shoulder_pin.solve.certify`
(the one certifier), the proposers (:mod:`~shoulder_pin.solve.linalg`,
:mod:`~shoulder_pin.solve.predict`, :mod:`~shoulder_pin.solve.piqp_qp`,
:mod:`~shoulder_pin.solve.least_violation`, :mod:`~shoulder_pin.solve.exact`), the engine that
runs them (:mod:`~shoulder_pin.solve.engine`), its answer (:mod:`~shoulder_pin.solve.result`) and
the array entry point :func:`~shoulder_pin.solve.recruitment.recruit`. With the ``fast`` extra,
:mod:`~shoulder_pin.solve.kernel` (loops in :mod:`~shoulder_pin.solve.kernel_loops`, the only
importer of numba here) settles most frames in one compiled sweep and checks the certifier's KKT
conditions compiled (``RecruitmentOptions(kernel=...)``).
"""
