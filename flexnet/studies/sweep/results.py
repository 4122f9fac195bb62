"""Sweep results: labelled arrays, and their NetCDF, JSON and CSV files."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexnet.errors import ModelError
from flexnet.studies.sweep.progress import PointsResult
from flexnet.studies.sweep.roles import grid_points

__all__ = ["SweepResult"]


#: Result arrays that count zeros (integers in every file format).
COUNT_KEYS = ("cnmp", "rnmp", "mmp", "indeterminate", "out_of_band")


@dataclass
class SweepResult(PointsResult):
    """Labelled results of a sweep.

    ``axes`` maps each grid parameter to its values (grid order, first axis
    first); arrays in ``data`` have shape ``shape`` (+ trailing mode axes).
    For random samples ``axes`` is ``{"sample": 0..N-1}`` and ``samples``
    holds the drawn parameter values.

    A partial result (an interrupted sweep, see :func:`flexnet.studies.sweep.sweep`'s
    ``checkpoint``) has ``data["done"]``, True for the points computed; the
    others hold NaN (0 for counts, False for flags).  ``fingerprint``
    identifies the sweep that made it, so that resuming checks it is the same.
    """

    mechanism: str
    input: str
    output: str
    axes: dict[str, np.ndarray]
    data: dict[str, np.ndarray]
    samples: dict[str, np.ndarray] = field(default_factory=dict)
    elapsed_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    fingerprint: str = ""

    @property
    def points(self) -> int:
        return int(np.prod(self.shape))

    def to_json(self) -> dict[str, Any]:
        """The JSON contract of ``flexnet sweep --json``."""
        disc = self.data["discriminant"]
        return {
            "mechanism": self.mechanism,
            "input": self.input,
            "output": self.output,
            "axes": {k: v.tolist() for k, v in self.axes.items()},
            "cnmp": self.data["cnmp"].tolist(),
            "discriminant": None if np.all(np.isnan(disc)) else np.where(np.isnan(disc), None, disc).tolist(),
            "phase_drop_deg": self.data["phase_drop_deg"].tolist(),
            **(
                {"band_limit_hz": np.where(np.isnan(b), None, b).tolist()}
                if (b := self.data.get("band_limit_hz")) is not None
                else {}
            ),
            "frequencies_hz": self.data["frequencies_hz"].tolist(),
            "samples": {k: v.tolist() for k, v in self.samples.items()},
            "points": self.points,
            "elapsed_s": self.elapsed_s,
            "notes": self.notes,
            "complete": self.complete,
            **({"done": self.done.tolist()} if not self.complete else {}),
            "fingerprint": self.fingerprint,
        }

    def to_xarray(self):
        """An xarray.Dataset with the parameter axes as dimensions (needs the ``netcdf`` extra)."""
        import xarray as xr

        dims = list(self.axes)
        variables = {}
        for name, array in self.data.items():
            extra = [f"{name}_{i}" for i in range(array.ndim - len(dims))]
            if name == "frequencies_hz":
                extra = ["mode"]
            elif name == "shapes":
                extra = ["coordinate", "mode"]
            variables[name] = (dims + extra, array.astype(float) if array.dtype == bool else array)
        for name, values in self.samples.items():
            variables[f"sample_{name}"] = (dims, values)
        ds = xr.Dataset(variables, coords={k: v for k, v in self.axes.items()})
        ds.attrs.update(
            mechanism=self.mechanism,
            input=self.input,
            output=self.output,
            elapsed_s=self.elapsed_s,
            fingerprint=self.fingerprint,
        )
        ds["frequencies_hz"].attrs["units"] = "Hz"
        ds["phase_drop_deg"].attrs["units"] = "deg"
        return ds

    def save(self, path: str) -> None:
        """Save as NetCDF (``.nc``), JSON (``.json``) or CSV (``.csv``, one row per point)."""
        import json

        if path.endswith(".nc"):
            self.to_xarray().to_netcdf(path, engine="h5netcdf")
        elif path.endswith(".json"):
            with open(path, "w") as fh:
                json.dump({**self.to_json(), "data": {k: v.tolist() for k, v in self.data.items()}}, fh)
        elif path.endswith(".csv"):
            self._save_csv(path)
        else:
            raise ModelError(f"unknown result format `{path}`: use .nc, .json or .csv")

    def _save_csv(self, path: str) -> None:
        import csv

        flat = {**grid_points(self.axes), **{f"sample_{k}": v for k, v in self.samples.items()}}
        columns = list(flat) + [k for k, v in self.data.items() if v.ndim == len(self.axes)]
        modes = self.data["frequencies_hz"].shape[-1]
        with open(path, "w", newline="") as fh:
            fh.write(
                f"# flexnet sweep; mechanism={self.mechanism}; input={self.input}; output={self.output}; "
                f"axes={','.join(self.axes)}; elapsed_s={self.elapsed_s!r}; fingerprint={self.fingerprint}\n"
            )
            writer = csv.writer(fh)
            writer.writerow(columns + [f"f{i + 1}_hz" for i in range(modes)])
            freq = self.data["frequencies_hz"].reshape(-1, modes)
            for k in range(self.points):
                row = [flat[c][k] for c in flat] + [self.data[c].ravel()[k] for c in columns[len(flat) :]]
                writer.writerow(row + list(freq[k]))

    @classmethod
    def _load_csv(cls, path: str) -> SweepResult:
        import csv

        with open(path, newline="") as fh:
            header = dict(part.strip().split("=", 1) for part in fh.readline().lstrip("# ").split(";")[1:])
            rows = list(csv.DictReader(fh))
        names = header["axes"].split(",")
        axes = {n: np.unique(np.array([float(r[n]) for r in rows])) for n in names}
        if names == ["sample"]:
            axes = {"sample": np.arange(len(rows))}
        shape = tuple(len(v) for v in axes.values())
        freq_columns = [c for c in rows[0] if c.startswith("f") and c.endswith("_hz") and c[1:-3].isdigit()]
        data: dict[str, np.ndarray] = {}
        samples = {
            c.removeprefix("sample_"): np.array([float(r[c]) for r in rows])
            for c in rows[0]
            if c.startswith("sample_")
        }
        for column in rows[0]:
            if column in names or column in freq_columns or column.startswith("sample_"):
                continue
            raw = [r[column] for r in rows]
            if raw[0] in ("True", "False"):
                data[column] = np.array([v == "True" for v in raw]).reshape(shape)
            elif column in COUNT_KEYS:
                data[column] = np.array([int(float(v)) for v in raw]).reshape(shape)
            else:
                data[column] = np.array([float(v) for v in raw]).reshape(shape)
        data["frequencies_hz"] = np.array([[float(r[c]) for c in freq_columns] for r in rows]).reshape(
            shape + (len(freq_columns),)
        )
        return cls(
            header["mechanism"],
            header["input"],
            header["output"],
            axes,
            data,
            samples,
            float(header["elapsed_s"]),
            fingerprint=header.get("fingerprint", ""),
        )

    @classmethod
    def load(cls, path: str) -> SweepResult:
        """Reload a result saved as ``.nc``, ``.json`` or ``.csv``."""
        import json

        if path.endswith(".csv"):
            return cls._load_csv(path)

        if path.endswith(".nc"):
            import xarray as xr

            ds = xr.load_dataset(path, engine="h5netcdf")
            dims = [d for d in ds["cnmp"].dims]
            axes = {d: ds[d].values for d in dims}
            data = {k: ds[k].values for k in ds.data_vars if not k.startswith("sample_")}
            samples = {
                k.removeprefix("sample_"): ds[k].values for k in ds.data_vars if k.startswith("sample_")
            }
            return cls(
                ds.attrs["mechanism"],
                ds.attrs["input"],
                ds.attrs["output"],
                axes,
                data,
                samples,
                float(ds.attrs["elapsed_s"]),
                fingerprint=str(ds.attrs.get("fingerprint", "")),
            )
        with open(path) as fh:
            raw = json.load(fh)
        axes = {k: np.asarray(v) for k, v in raw["axes"].items()}
        data = {k: np.asarray(v, dtype=int if k in COUNT_KEYS else float) for k, v in raw["data"].items()}
        samples = {k: np.asarray(v) for k, v in raw.get("samples", {}).items()}
        return cls(
            raw["mechanism"],
            raw["input"],
            raw["output"],
            axes,
            data,
            samples,
            raw["elapsed_s"],
            raw.get("notes", []),
            raw.get("fingerprint", ""),
        )
