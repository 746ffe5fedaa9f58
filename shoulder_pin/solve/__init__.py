"""Muscle recruitment for any problem ``A F = b``, ``lower <= F <= upper``: no shoulder inside.

The only room that imports PIQP.
"""
