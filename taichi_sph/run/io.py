"""Run output: HDF5 snapshots with an XDMF sidecar, and atomic JSON/CSV writes.

Each snapshot is written with the file opened, written and closed again, with Ctrl-C
held back until the file is closed, so `particles.h5` is readable after any stop.
"""
import contextlib
import json
import os
import signal
import threading

import h5py
import numpy as np

SNAPSHOT_FIELDS = ("position", "velocity", "density", "pressure", "kind", "id")
# written when the snapshot's data holds them (free_surface.py): name -> XDMF (type, dims, number, bytes)
OPTIONAL_FIELDS = {"free_surface": ("Scalar", "", "Int", 4), "position_divergence": ("Scalar", "", "Float", 8)}
XDMF_FIELDS = {"velocity": ("Vector", " 2", "Float", 8), "density": ("Scalar", "", "Float", 8),
               "pressure": ("Scalar", "", "Float", 8), "kind": ("Scalar", "", "Int", 4),
               "id": ("Scalar", "", "Int", 4), **OPTIONAL_FIELDS}


DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # those a scene run answers (interrupt.py)


@contextlib.contextmanager
def interrupts_deferred():
    """Holds SIGINT and SIGTERM back for the duration of the block, then re-delivers the first
    that came to the handler installed before (taichi_sph/run/interrupt.py's in a scene run)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    previous = {sig: signal.signal(sig, lambda s, f: received.append(s)) for sig in DEFERRED_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if received:
            signal.raise_signal(received[0])


@contextlib.contextmanager
def _replaced_atomically(path):
    """Yields a temporary name to write; renames it onto `path` at the end. Ctrl-C is held back
    meanwhile (so no temporary file is left behind), and a failed write removes it."""
    tmp = f"{path}.tmp{os.getpid()}"
    with interrupts_deferred():
        try:
            yield tmp
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)


def write_text_atomic(path, text):
    with _replaced_atomically(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


def write_json_atomic(path, obj):
    write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")


def write_csv(path, header, columns):
    """Writes columns (equal-length sequences, one per header name) as a CSV with one header line,
    comma-separated, 10 significant digits; atomically: a reader sees the old file or the new."""
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    with _replaced_atomically(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")


def append_csv(path, header, columns):
    """Appends rows to a CSV file, writing the header first when the file is new. Ctrl-C is
    held back meanwhile, so the file always ends with a whole row."""
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    with interrupts_deferred():
        new = not os.path.exists(path)
        with open(path, "a") as f:
            np.savetxt(f, data, delimiter=",", header=",".join(header) if new else "", comments="",
                       fmt="%.10g")


class SnapshotWriter:
    """Appends snapshots to `particles.h5` as /snapshots/NNNNNN groups."""

    def __init__(self, out_dir, attrs=None, name="particles"):
        self.h5_path = os.path.join(out_dir, f"{name}.h5")
        self.xdmf_path = os.path.join(out_dir, f"{name}.xmf")
        self.entries = []  # (index, time, n, fields written)
        with interrupts_deferred(), h5py.File(self.h5_path, "w") as f:
            f.create_group("snapshots")
            for k, v in (attrs or {}).items():
                f.attrs[k] = v if not isinstance(v, (dict, list, tuple)) else json.dumps(v)
        self._write_xdmf()

    def write(self, time, step, data):
        index = len(self.entries)
        order = np.argsort(data["id"], kind="stable")  # stored in particle-id order
        with interrupts_deferred():
            with h5py.File(self.h5_path, "a") as f:
                g = f["snapshots"].create_group(f"{index:06d}")
                g.attrs["time"] = float(time)
                g.attrs["step"] = int(step)
                keys = SNAPSHOT_FIELDS + tuple(k for k in OPTIONAL_FIELDS if k in data)
                for key in keys:
                    values = np.asarray(data[key])[order]
                    # one layout whatever the run's precision: the XDMF sidecar declares f64 and i32
                    values = values.astype(np.float64 if values.dtype.kind == "f" else np.int32)
                    g.create_dataset(key, data=values)
                f.flush()
            self.entries.append((index, float(time), len(order), keys))
            self._write_xdmf()
        return index

    def _write_xdmf(self):
        base = os.path.basename(self.h5_path)
        grids = []
        for index, t, n, keys in self.entries:
            path = f"{base}:/snapshots/{index:06d}"
            attrs = "".join(
                f'<Attribute Name="{name}" AttributeType="{kind}" Center="Node">'
                f'<DataItem Dimensions="{n}{dims}" NumberType="{nt}" Precision="{prec}" Format="HDF">'
                f'{path}/{name}</DataItem></Attribute>\n'
                for name, (kind, dims, nt, prec) in XDMF_FIELDS.items() if name in keys)
            grids.append(
                f'<Grid Name="t{index}" GridType="Uniform"><Time Value="{t:.9g}"/>\n'
                f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>\n'
                f'<Geometry GeometryType="XY"><DataItem Dimensions="{n} 2" NumberType="Float" '
                f'Precision="8" Format="HDF">{path}/position</DataItem></Geometry>\n{attrs}</Grid>\n')
        text = ('<?xml version="1.0"?>\n<Xdmf Version="3.0"><Domain>\n'
                '<Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n'
                + "".join(grids) + "</Grid></Domain></Xdmf>\n")
        write_text_atomic(self.xdmf_path, text)


def read_snapshots(path):
    """[(time, {field: array}), ...] in time order, with h5py alone."""
    out = []
    with h5py.File(path, "r") as f:
        for name in sorted(f["snapshots"].keys()):
            g = f["snapshots"][name]
            out.append((float(g.attrs["time"]), {k: g[k][()] for k in g.keys()}))
    return out
