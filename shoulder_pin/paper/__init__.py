"""Terrier et al. (2010): its movements, its reported numbers, the reproduction study and report.

Nothing in ``model`` or ``solve`` imports this room.
"""
