"""Fitting gaits to measured vertical ground reaction forces (GRF): the data side.

Load a recording (:func:`load_grf_csv`, :func:`load_builtin`), segment it into strides,
average on normalised stride time t/T and normalise by body weight
(:func:`stride_average`, its knobs in :class:`AveragingOptions`). Bad data raises
:class:`GrfDataError`. See docs/data.md.
"""

from .averaging import StrideAverage, average_strides, contralateral_name, mirror_half_stride, stride_mean
from .data import load_grf_csv
from .datasets import available, load_builtin
from .errors import GrfDataError
from .normalisation import normalise_body_weight
from .prepare import AveragingOptions, stride_average
from .recording import NEGATIVE_TOLERANCE, GrfRecording
from .segmentation import RejectedStride, Strides, detect_contacts, segment_strides

__all__ = [
    "AveragingOptions",
    "GrfDataError",
    "GrfRecording",
    "NEGATIVE_TOLERANCE",
    "RejectedStride",
    "StrideAverage",
    "Strides",
    "available",
    "average_strides",
    "contralateral_name",
    "detect_contacts",
    "load_builtin",
    "load_grf_csv",
    "mirror_half_stride",
    "normalise_body_weight",
    "segment_strides",
    "stride_average",
    "stride_mean",
]
