"""The former single file module of shoulder_pin.io, kept as a re-export for existing imports.

New code imports from the modules themselves: :mod:`shoulder_pin.io.atomic` (atomic writes),
:mod:`shoulder_pin.io.cells` (number format, metadata values), :mod:`shoulder_pin.io.text_table`,
:mod:`shoulder_pin.io.csv_table` and :mod:`shoulder_pin.io.storage` (OpenSim ``.sto``/``.mot``).
"""

from shoulder_pin.io.atomic import atomic_write_text, atomic_writer, check_targets
from shoulder_pin.io.cells import decode_metadata_value, encode_metadata_value, jsonable
from shoulder_pin.io.csv_table import parse_csv_text, read_table_csv, write_table_csv
from shoulder_pin.io.storage import (
    STO_RESERVED_KEYS,
    decode_codes,
    parse_sto_text,
    read_sto_table,
    write_sto,
)
from shoulder_pin.io.text_table import TextTable

__all__ = [
    "STO_RESERVED_KEYS",
    "TextTable",
    "atomic_write_text",
    "atomic_writer",
    "check_targets",
    "decode_codes",
    "decode_metadata_value",
    "encode_metadata_value",
    "jsonable",
    "parse_csv_text",
    "parse_sto_text",
    "read_sto_table",
    "read_table_csv",
    "write_sto",
    "write_table_csv",
]
