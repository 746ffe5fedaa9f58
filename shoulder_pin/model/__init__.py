"""The physics of the shoulder: parameters, kinematics, the arm in Pinocchio, wrapping, moments.

Imports only NumPy, SciPy, Pinocchio and :mod:`shoulder_pin.errors`; nothing of ``solve``, ``io``,
``paper``, ``viz`` or the pipeline (``tests/test_architecture.py`` holds this).
"""
