"""BarChart columns built directly as Arrow arrays (no ROS).

Rerun's own conversion of a numpy vector into a ``TensorData`` (a BarChart's values and
abscissa) casts a dense union in Python, about 0.3 ms per tensor, and accepts one tensor per
call (no batches), so a cockpit frame of six bar charts logged row by row cost about 5 ms. The
arrays built here hold many tensors at once, equal element and type to Rerun's conversion of
each (tests/ros/test_rerun_arrays.py checks that against the installed rerun-sdk); Rerun takes
an Arrow array of its own type as it is.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa
from rerun.components import ColorBatch, TensorDataBatch

_TENSOR = TensorDataBatch._ARROW_DATATYPE
_BUFFER = _TENSOR.field("buffer").type  # dense union, one child per element type
_F64 = [f.name for f in _BUFFER].index("F64")
_F64_LIST = _BUFFER[_F64].type
_EMPTY_CHILDREN = [pa.nulls(0, type=f.type) for f in _BUFFER]
_SHAPE = _TENSOR.field("shape").type
_NAMES = _TENSOR.field("names").type


def tensors_f64(vectors: Sequence[np.ndarray]) -> pa.Array:
    """1-D float64 vectors as a ``TensorData`` array, one element per vector (shape [n], no
    names): the rows of a BarChart's values or abscissa column."""
    flat = [np.asarray(v, dtype=np.float64).ravel() for v in vectors]
    k = len(flat)
    sizes = np.array([v.size for v in flat], dtype=np.int64)
    offsets = np.zeros(k + 1, dtype=np.int32)
    np.cumsum(sizes, out=offsets[1:])
    values = np.concatenate(flat) if k else np.zeros(0)
    children = list(_EMPTY_CHILDREN)
    children[_F64] = pa.ListArray.from_arrays(pa.array(offsets), pa.array(values), type=_F64_LIST)
    type_ids = pa.py_buffer(np.full(k, _F64, dtype=np.int8))
    value_offsets = pa.py_buffer(np.arange(k, dtype=np.int32))
    buffer = pa.Array.from_buffers(
        type=_BUFFER, length=k, buffers=[None, type_ids, value_offsets], children=children
    )
    shape = pa.ListArray.from_arrays(
        pa.array(np.arange(k + 1, dtype=np.int32)),
        pa.array(sizes.astype(np.uint64)),
        type=_SHAPE,
    )
    return pa.StructArray.from_arrays(
        [shape, pa.nulls(k, type=_NAMES), buffer], fields=list(_TENSOR)
    )


def color(rgba: tuple[int, ...]) -> int:
    """A colour as Rerun packs it (0xRRGGBBAA), computed once per colour."""
    return ColorBatch(rgba).as_arrow_array()[0].as_py()


def repeat(packed: int, k: int) -> pa.Array:
    """A Color component array holding ``packed`` ``k`` times (one per row)."""
    return pa.array(np.full(k, packed, dtype=np.uint32), type=ColorBatch._ARROW_DATATYPE)
