"""External loads from files, as OpenSim users give them: an ExternalLoads ``.xml`` and its data.

OpenSim's ``ExternalLoads`` file lists ``ExternalForce`` objects, each naming the body it acts on
(``applied_to_body``), the frames of its force and point (``force_expressed_in_body``,
``point_expressed_in_body``) and the column prefixes of its force, point and torque in a data file
(``force_identifier`` ``hand_force_v`` -> columns ``hand_force_vx``, ``_vy``, ``_vz``; likewise
``point_identifier`` and ``torque_identifier``), the data file being ``<datafile>``: a ``.mot`` or
``.sto`` with a ``time`` column (forces in N, points in m, torques in N m)::

    <OpenSimDocument Version="40000">
      <ExternalLoads name="loads">
        <objects>
          <ExternalForce name="hand_load">
            <applied_to_body>hand</applied_to_body>
            <force_expressed_in_body>ground</force_expressed_in_body>
            <point_expressed_in_body>hand</point_expressed_in_body>
            <force_identifier>hand_force_v</force_identifier>
            <point_identifier>hand_force_p</point_identifier>
            <torque_identifier>hand_torque_</torque_identifier>
          </ExternalForce>
        </objects>
        <datafile>hand_load.mot</datafile>
      </ExternalLoads>
    </OpenSimDocument>

A bare ``.mot``/``.sto`` is read with the same column names: every prefix P with ``P force_vx``
columns is one load on the body that P names (``hand_`` -> the hand; another prefix -> the hand),
its point (``P force_px``...) in that body's frame, its torque ``P torque_x``...

Bodies: MoBL-ARMS's ``humerus``, ``ulna`` and ``radius`` (our forearm), ``hand`` (and
``proximal_row``), with or without a side (``_r``, ``r_``). Forces and torques must be expressed
in ``ground``, which is our fixed frame (x anterior, y up, z lateral), with its origin at the
glenohumeral centre for points expressed in ``ground``; a point expressed in the body is in our
segment frame (:mod:`shoulder_pin.model.external_loads`: origins at the shoulder, elbow, wrist).
The loads are interpolated linearly onto the motion's times, which the file must cover.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from shoulder_pin.errors import MotionFileError
from shoulder_pin.io.storage import parse_sto_text
from shoulder_pin.io.text_table import TextTable
from shoulder_pin.model.external_loads import ExternalLoad

_BODY_NAMES = {
    "humerus": "humerus",
    "ulna": "forearm",
    "radius": "forearm",
    "forearm": "forearm",
    "hand": "hand",
    "proximal_row": "hand",
}


def opensim_body(name: str) -> str | None:
    """Our segment for an OpenSim body name (``humerus_r`` -> ``humerus``), None if unknown."""
    key = name.strip().lower()
    for side in ("_r", "_l"):
        key = key.removesuffix(side)
    for side in ("r_", "l_"):
        key = key.removeprefix(side)
    return _BODY_NAMES.get(key)


def _xyz(table: TextTable, prefix: str, time_s: np.ndarray, t: np.ndarray) -> np.ndarray | None:
    labels = [prefix + axis for axis in "xyz"]
    present = [lab in table.labels for lab in labels]
    if not any(present):
        return None
    if not all(present):
        missing = [lab for lab, ok in zip(labels, present, strict=True) if not ok]
        raise MotionFileError(f"{table.path}: columns {missing} missing (x, y and z are needed)")
    cols = [np.interp(time_s, t, table.numeric_column(lab, finite=True)) for lab in labels]
    return np.column_stack(cols)


def _times(table: TextTable, time_s: np.ndarray) -> np.ndarray:
    t = table.numeric_column("time", finite=True)
    if np.any(np.diff(t) <= 0):
        raise MotionFileError(f"{table.path}: time is not strictly increasing")
    lo, hi = float(time_s.min()), float(time_s.max())
    tol = 1e-9 * max(1.0, abs(hi))
    if lo < t[0] - tol or hi > t[-1] + tol:
        raise MotionFileError(
            f"{table.path}: the loads cover t = {t[0]:g} to {t[-1]:g} s, the motion {lo:g} to"
            f" {hi:g} s: the file must cover the motion"
        )
    return t


def _load(
    table: TextTable,
    time_s: np.ndarray,
    name: str,
    body: str,
    ids: tuple[str, str | None, str | None],
    point_frame: str,
) -> ExternalLoad:
    t = _times(table, time_s)
    force_id, point_id, torque_id = ids
    force = _xyz(table, force_id, time_s, t)
    if force is None:
        raise MotionFileError(
            f"{table.path}: no columns {force_id}x, {force_id}y, {force_id}z for the force of"
            f" {name!r} (columns: {', '.join(table.labels)})"
        )
    point = None if point_id is None else _xyz(table, point_id, time_s, t)
    torque = None if torque_id is None else _xyz(table, torque_id, time_s, t)
    return ExternalLoad(
        force_N=force,
        point_m=point,
        torque_Nm=np.zeros(3) if torque is None else torque,
        body=body,
        point_frame=point_frame,
        name=name,
    )


def _text(node: ET.Element, tag: str, path: Path, name: str) -> str:
    child = node.find(tag)
    if child is None or not (child.text or "").strip():
        raise MotionFileError(f"{path}: ExternalForce {name!r} has no <{tag}>")
    return (child.text or "").strip()


def _from_xml(path: Path, time_s: np.ndarray) -> list[ExternalLoad]:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise MotionFileError(f"{path}: not an XML file: {exc}") from exc
    loads_node = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads_node is None:
        raise MotionFileError(f"{path}: no <ExternalLoads> element (an OpenSim ExternalLoads file)")
    datafile = (loads_node.findtext("datafile") or "").strip()
    if not datafile:
        raise MotionFileError(f"{path}: <ExternalLoads> has no <datafile>")
    data_path = (path.parent / datafile) if not Path(datafile).is_absolute() else Path(datafile)
    table = parse_sto_text(data_path)
    loads = []
    for node in loads_node.iter("ExternalForce"):
        name = node.get("name", "external_force")
        applied = _text(node, "applied_to_body", path, name)
        body = opensim_body(applied)
        if body is None:
            raise MotionFileError(
                f"{path}: ExternalForce {name!r} acts on {applied!r}: the arm's bodies are the"
                " humerus, the forearm (ulna, radius) and the hand"
            )
        force_in = _text(node, "force_expressed_in_body", path, name)
        if force_in.lower() != "ground":
            raise MotionFileError(
                f"{path}: ExternalForce {name!r}: force_expressed_in_body {force_in!r}; only"
                " 'ground' is supported"
            )
        point_in = (node.findtext("point_expressed_in_body") or "ground").strip()
        if point_in.lower() == "ground":
            point_frame = "ground"
        elif opensim_body(point_in) == body:
            point_frame = "body"
        else:
            raise MotionFileError(
                f"{path}: ExternalForce {name!r}: point_expressed_in_body {point_in!r} is neither"
                f" 'ground' nor the body it acts on ({applied!r})"
            )
        ids = (
            _text(node, "force_identifier", path, name),
            (node.findtext("point_identifier") or "").strip() or None,
            (node.findtext("torque_identifier") or "").strip() or None,
        )
        loads.append(_load(table, time_s, name, body, ids, point_frame))
    if not loads:
        raise MotionFileError(f"{path}: no <ExternalForce> in <ExternalLoads>")
    return loads


def read_external_loads(path: str | os.PathLike[str], time_s: np.ndarray) -> list[ExternalLoad]:
    """Read external loads (OpenSim ExternalLoads ``.xml``, or a bare ``.mot``/``.sto``).

    Args:
        path: the file (see the module docstring).
        time_s: the motion's times, shape (n,) [s]; the loads are interpolated onto them.

    Returns:
        One :class:`~shoulder_pin.model.external_loads.ExternalLoad` per force, per frame (n, 3).

    Raises:
        MotionFileError: a missing file, body, column or time range, named.
    """
    p = Path(path)
    time_s = np.asarray(time_s, dtype=float)
    if p.suffix.lower() == ".xml":
        if not p.is_file():
            raise MotionFileError(f"{p}: no such external loads file")
        return _from_xml(p, time_s)
    table = parse_sto_text(p)
    prefixes = [lab[: -len("force_vx")] for lab in table.labels if lab.endswith("force_vx")]
    if not prefixes:
        raise MotionFileError(
            f"{p}: no force columns (…force_vx, …force_vy, …force_vz); columns:"
            f" {', '.join(table.labels)}"
        )
    return [
        _load(
            table,
            time_s,
            prefix.rstrip("_") or "load",
            opensim_body(prefix.rstrip("_")) or "hand",
            (prefix + "force_v", prefix + "force_p", prefix + "torque_"),
            "body",
        )
        for prefix in prefixes
    ]
