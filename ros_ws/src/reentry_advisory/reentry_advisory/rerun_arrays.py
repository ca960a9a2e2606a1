"""BarChart components built directly as Arrow arrays (no ROS).

Rerun's own conversion of a numpy vector into a ``TensorData`` (the BarChart's values and
abscissa) casts a dense union in Python and costs about 0.3 ms per tensor, so a cockpit frame of
six bar charts cost about 5 ms. The arrays built here are equal, element and type, to Rerun's
(tests/ros/test_rerun_arrays.py checks that against the installed rerun-sdk), and Rerun takes an
Arrow array of its own type as it is: the .rrd holds the same bytes' worth of components.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.components import ColorBatch, TensorDataBatch

_TENSOR = TensorDataBatch._ARROW_DATATYPE
_BUFFER = _TENSOR.field("buffer").type  # dense union, one child per element type
_F64 = [f.name for f in _BUFFER].index("F64")
_F64_LIST = _BUFFER[_F64].type
_EMPTY_CHILDREN = [pa.nulls(0, type=f.type) for f in _BUFFER]
_SHAPE = _TENSOR.field("shape").type
_NO_NAMES = pa.nulls(1, type=_TENSOR.field("names").type)
_TYPE_ID = pa.array([_F64], type=pa.int8()).buffers()[1]
_OFFSET = pa.array([0], type=pa.int32()).buffers()[1]


def tensor_f64(values: np.ndarray) -> pa.Array:
    """A 1-D float64 vector as a one-element ``TensorData`` array (shape [n], no names)."""
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    inner = pa.Array.from_buffers(
        _F64_LIST.value_type, len(v), [None, pa.py_buffer(v)]
    )  # zero-copy view of the numpy buffer
    child = pa.ListArray.from_arrays(pa.array([0, len(v)], type=pa.int32()), inner, type=_F64_LIST)
    children = list(_EMPTY_CHILDREN)
    children[_F64] = child
    buffer = pa.Array.from_buffers(
        type=_BUFFER, length=1, buffers=[None, _TYPE_ID, _OFFSET], children=children
    )
    shape = pa.array([[len(v)]], type=_SHAPE)
    return pa.StructArray.from_arrays([shape, _NO_NAMES, buffer], fields=list(_TENSOR))


def color(rgba: tuple[int, ...]) -> pa.Array:
    """A colour as Rerun's Color component array (built once per colour, reused per frame)."""
    return ColorBatch(rgba).as_arrow_array()


def bar_chart(
    values: np.ndarray, abscissa: np.ndarray, color_array: pa.Array, widths: np.ndarray
) -> rr.BarChart:
    """``rr.BarChart(values, abscissa=..., color=..., widths=...)`` from prebuilt arrays
    (``color_array`` from ``color``; widths in abscissa units)."""
    return rr.BarChart(
        tensor_f64(values),
        abscissa=tensor_f64(abscissa),
        color=color_array,
        widths=pa.array(np.asarray(widths, dtype=np.float32)),
    )
