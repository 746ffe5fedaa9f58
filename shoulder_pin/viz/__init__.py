"""Plots (matplotlib) and the Meshcat viewer: the only room that imports either."""
