"""The figures of a SPEC's new wheel: the start of every limit's crossing and of the plots.

The flange parameters are measured by :func:`profcon_core.profiles.flange_parameters`, whose
kernels are compiled with numba: the web process loads them (from the on-disk cache) on the
first request that needs a new wheel's figures.
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Any

import numpy as np

from profcon_core.lifecycle import WheelMetrics


def _wheel_of(spec: dict[str, Any]) -> dict[str, Any]:
    wheel: dict[str, Any] = (spec.get("profiles") or {}).get("wheel") or {"builtin": "s1002"}
    return wheel


def _points_of(wheel: dict[str, Any]) -> np.ndarray:
    from profcon_core.lifecycle import runner

    return runner.new_wheel_points_mm({"profiles": {"wheel": wheel}})


def nominal_points(spec: dict[str, Any]) -> np.ndarray:
    """Return the new profile the SPEC's run starts from, (n, 2) points (y, z) [mm].

    The run's own points (:func:`profcon_core.lifecycle.runner.new_wheel_points_mm`), which
    its snapshots keep where the wheel did not wear.
    """
    return _points_of(_wheel_of(spec))


def new_wheel_metrics(spec: dict[str, Any], wheels: list[str]) -> dict[str, WheelMetrics]:
    """Sd, Sh, qR and the datum ordinate of the SPEC's new wheel profile, for each of ``wheels``.

    Every wheel starts from the same nominal profile; the conicity of a lone wheel is not
    defined (NaN). Measured once per profile and process (a study table asks for every job).
    [mm]

    Raises
    ------
    ValueError
        The profile cannot be measured (:class:`~profcon_core.profiles.ProfileError`).
    """
    new = _flange_parameters(json.dumps(_wheel_of(spec), sort_keys=True))
    return {
        w: WheelMetrics(
            sd_mm=new.sd_mm,
            sh_mm=new.sh_mm,
            qr_mm=new.qr_mm,
            conicity=np.nan,
            datum_z_mm=new.z_datum_mm,
        )
        for w in wheels
    }


@lru_cache(maxsize=32)
def _flange_parameters(wheel_json: str) -> Any:
    from profcon_core.profiles import Profile, flange_parameters

    points = _points_of(json.loads(wheel_json))
    return flange_parameters(Profile(points, kind="wheel", source="profiles.wheel"))
