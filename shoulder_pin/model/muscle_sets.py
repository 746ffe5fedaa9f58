"""Derived muscle sets: a model's muscles split into heads (synthetic models of any size).

Used to check and measure that nothing per frame grows exponentially with the number of muscles
(``tests/test_muscle_sets.py``, the benchmark's muscle-count line): :func:`split_into_heads` turns
the paper's six muscles into twelve, eighteen, ... with the same total PCSA and nearby paths.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from shoulder_pin.model.parameters import ModelParameters, parameters_from_dict


def split_into_heads(
    params: ModelParameters, heads: int = 2, spread_mm: float = 6.0
) -> ModelParameters:
    """Split every muscle into ``heads`` heads that share its insertion and sphere.

    Head j of muscle ``X`` is named ``X_j`` (j = 1..heads), has ``pcsa / heads`` and its origin
    moved by ``spread_mm * (j - (heads + 1) / 2)`` perpendicular to the origin's direction from the
    joint centre (in the plane spanned by that direction and Table 1's Z axis, or Y where the two
    are parallel), so the heads fan out like the fibres of a broad muscle. A move perpendicular to
    the origin's direction only takes it further from the joint centre (the default spheres'
    centre). The result is validated as a file would be.

    Args:
        params: the model to split (its file keys, ``params.raw``, are used).
        heads: number of heads per muscle, >= 1.
        spread_mm: distance between neighbouring heads' origins [mm].

    Returns:
        A model with ``heads * params.n_muscles`` muscles, in order X_1..X_heads per muscle.

    Raises:
        ValueError: heads < 1.
        ParameterError: a head is invalid (e.g. its origin inside an off-centre sphere).
    """
    if heads < 1:
        raise ValueError(f"heads = {heads}: must be >= 1")
    raw: dict[str, Any] = copy.deepcopy(dict(params.raw))
    muscles: dict[str, Any] = {}
    for name, node in raw["muscles"].items():
        origin = np.asarray(node["origin_mm"], dtype=float)
        u = origin / np.linalg.norm(origin)
        axis = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
        side = axis - (axis @ u) * u
        side /= np.linalg.norm(side)
        for j in range(1, heads + 1):
            head = dict(node)
            offset = spread_mm * (j - (heads + 1) / 2.0)
            head["origin_mm"] = [float(x) for x in origin + offset * side]
            head["pcsa_cm2"] = float(node["pcsa_cm2"]) / heads
            head["long_name"] = f"{node.get('long_name', name)}, head {j} of {heads}"
            muscles[f"{name}_{j}" if heads > 1 else name] = head
    raw["muscles"] = muscles
    raw["model"] = {
        **raw["model"],
        "name": f"{raw['model']['name']} (each muscle in {heads} heads)",
    }
    return parameters_from_dict(raw, source=f"{params.source}, split into {heads} heads")
