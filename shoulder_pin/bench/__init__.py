"""The benchmark and the naive per-frame reference it is measured against."""
