"""Named presets: documented alternatives to the packaged parameters, as sets of overrides.

A preset is applied like ``--set`` overrides on top of a parameter file
(``load_parameters(overrides=PRESETS["textbook-rhythm"].overrides)``, or ``--preset NAME`` on the
command line). The packaged file is the default reading of the paper; each preset is another
reading of one of its ambiguous choices.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from shoulder_pin.errors import ParameterError


@dataclasses.dataclass(frozen=True)
class Preset:
    """A named set of parameter overrides.

    Attributes:
        name: the preset's name (``--preset NAME``).
        overrides: file key -> value, as for :meth:`ModelParameters.with_overrides`.
        description: what the preset stands for, with its source.
    """

    name: str
    overrides: Mapping[str, Any]
    description: str


PRESETS: Mapping[str, Preset] = MappingProxyType(
    {
        p.name: p
        for p in (
            Preset(
                "textbook-rhythm",
                MappingProxyType({"rhythm.scapular_ratio": 1.0 / 3.0}),
                "the textbook reading of the 2:1 rhythm, glenohumeral : scapulothoracic = 2 : 1"
                " (k = 1/3); the paper's Fig. 3 puts the AD/PD crossings where k = 1/2 does",
            ),
        )
    }
)
"""The presets by name."""


def preset(name: str) -> Preset:
    """The preset called ``name``.

    Raises:
        ParameterError: unknown name (the message lists the presets).
    """
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError(
            f"unknown preset {name!r}: choose one of {', '.join(PRESETS)}"
        ) from None
