"""The ugv toolchain from Python (docs/python.md).

Datasets from numpy arrays, pandas DataFrames or the files the command line
reads; identification with the request and defaults of ``ugv identify``;
models that simulate and predict on arrays and read and write the command
line's model files; the digital twin and its recording protocol; missions in
closed loop and Monte-Carlo runs; controllers stepped one sample at a time; a
client of a running ``ugv-firmware``.

Long calls release the GIL and stop on Ctrl-C (KeyboardInterrupt). Bad input
raises :class:`InputError` (a ``ValueError``) with the library's one-line
message; an array of another dtype than float64 raises ``TypeError``.
"""

import numpy as _np

from ._ugv import (  # noqa: F401  (the public names of the package)
    Controller,
    Data,
    Dataset,
    Experiment,
    FirmwareClient,
    IdentifyResult,
    InputError,
    Model,
    Plant,
    SimRun,
    Twin,
    controller_names,
    data_from_arrays,
    identify_options,
    load_data,
    mission_names,
    montecarlo,
    record,
    simulate,
)
from ._ugv import identify as _identify

for _name in ("Controller", "Data", "Dataset", "Experiment", "FirmwareClient", "IdentifyResult",
              "InputError", "Model", "Plant", "SimRun", "Twin"):
    globals()[_name].__module__ = __name__  # ugv.InputError, not ugv._ugv.InputError

__all__ = [
    "Controller", "Data", "Dataset", "Experiment", "FirmwareClient", "IdentifyResult",
    "InputError", "Model", "Plant", "SimRun", "Twin", "controller_names", "data_from_arrays",
    "data_from_frame", "identify", "identify_options", "load_data", "mission_names",
    "montecarlo", "record", "simulate",
]


def identify(data, model=None, *, command="", data_path="", **options):
    """Identifies a model as ``ugv identify`` does (the same request, options and defaults).

    ``data`` is a :class:`Data` (``data_from_arrays``, ``data_from_frame``,
    ``load_data``) or a :class:`Dataset` (estimation data only). ``model`` is
    ``--model`` ("arx", "narx", "ss", "greybox", "auto"; None: implied by the
    options, else the automatic choice). Every other keyword is an option of
    the family, spelt with ``_`` for ``-`` (``max_iterations=0``,
    ``nonlinearity="polynomial"``, ``na=[2]``, ``no_intercept=True``).
    ``command`` and ``data_path`` are recorded in the model file's provenance.
    """
    if isinstance(data, Dataset):
        data = Data(data)
    return _identify(data, model, command=command, data_path=data_path, **options)


def data_from_frame(frame, inputs, outputs, sample_time_s, *, experiment=None, role=None,
                    detrend="none", lowpass_hz=0.0, clip_outliers=0.0):
    """Identification data from a pandas DataFrame.

    ``inputs`` and ``outputs`` are column names (they name the channels). The
    rows form one experiment, or one per value of the column ``experiment``
    (in order of appearance); the column ``role`` ("estimation" or
    "validation", constant within an experiment) sends experiments to the
    validation data, as a manifest's ``role:`` does. The columns are converted
    to float64 (a copy, as pandas stores them by column), then handed over as
    :func:`data_from_arrays` does.
    """
    groups = [(None, frame)] if experiment is None else list(
        frame.groupby(experiment, sort=False))
    parts = {"estimation": ([], [], []), "validation": ([], [], [])}
    for key, rows in groups:
        which = "estimation"
        if role is not None:
            roles = rows[role].unique()
            if len(roles) != 1 or roles[0] not in parts:
                raise InputError(f"{role}: experiment {key}: the role must be one of estimation, "
                                 f"validation for all its rows, not {list(roles)}")
            which = roles[0]
        us, ys, names = parts[which]
        us.append(_np.asfortranarray(rows[list(inputs)].to_numpy(dtype=_np.float64)))
        ys.append(_np.asfortranarray(rows[list(outputs)].to_numpy(dtype=_np.float64)))
        names.append(which if key is None else str(key))
    est_u, est_y, est_names = parts["estimation"]
    val_u, val_y, val_names = parts["validation"]
    if not est_u:
        raise InputError("no estimation experiment in the frame")
    return data_from_arrays(est_u, est_y, sample_time_s, val_u=val_u or None,
                            val_y=val_y or None, inputs=list(inputs), outputs=list(outputs),
                            detrend=detrend, lowpass_hz=lowpass_hz, clip_outliers=clip_outliers,
                            names=est_names, val_names=val_names or None)
