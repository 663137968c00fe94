"""A test campaign: simulate a list of manoeuvres together and return schema tables and metrics.

Pure library code (no MLflow, DVC or Hydra): ``run_campaign`` takes the vehicle, the manoeuvre specs
and the settings, and returns one clean table per test in the ``auvid.data.schema`` columns.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvid.data.schema import STATE
from auvid.vehicle.maneuvers import (
    KNOT,
    ManeuverBatch,
    ManeuverSpec,
    check_shows_enough,
    maneuver_metrics,
    time_scale,
)
from auvid.vehicle.model import FossenModel
from auvid.vehicle.noise import add_noise
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.simulator import integrate, trim_state


@dataclass
class CampaignSettings:
    sample_rate_hz: float = 25.0
    time_scaling: str = "body_lengths"
    full_length_m: float = 70.2  # paper Table 3
    full_speed_kn: float = 10.0  # paper Sec. 5.1
    max_step_s: float = 0.02
    approach_s: float = 1.0
    initial_depth_m: float = 10.0
    min_reversals: int = 4
    min_heading_change_deg: float = 360.0
    max_duration_s: float = 300.0
    settle_s: float = 30.0

    @classmethod
    def from_config(cls, maneuvers_cfg, simulate_cfg) -> CampaignSettings:
        full = maneuvers_cfg.get("full_scale", {}) or {}
        sim = dict(simulate_cfg)
        kwargs = {
            "sample_rate_hz": float(maneuvers_cfg.get("sample_rate_hz", 25.0)),
            "time_scaling": str(maneuvers_cfg.get("time_scaling", "body_lengths")),
            "full_length_m": float(full.get("length_m", 70.2)),
            "full_speed_kn": float(full.get("speed_kn", 10.0)),
        }
        for key in ("max_step_s", "approach_s", "initial_depth_m", "min_reversals",
                    "min_heading_change_deg", "max_duration_s", "settle_s"):
            if key in sim and sim[key] is not None:
                kwargs[key] = type(getattr(cls, key))(sim[key])
        settings = cls(**kwargs)
        settings.validate()
        return settings

    def validate(self) -> None:
        if not self.sample_rate_hz > 0:
            raise ValueError(f"maneuvers.sample_rate_hz must be positive, got {self.sample_rate_hz}")
        if not 0 < self.max_step_s <= 1.0 / self.sample_rate_hz + 1e-12:
            raise ValueError(f"simulate.max_step_s = {self.max_step_s} must be in (0, 1/sample_rate]")
        if self.min_reversals < 3:
            raise ValueError("simulate.min_reversals must be >= 3 (the period needs 3 executes)")
        if self.approach_s < 0 or self.max_duration_s <= 0:
            raise ValueError("simulate.approach_s must be >= 0 and max_duration_s > 0")

    def time_scale(self, params: VehicleParams) -> float:
        return time_scale(self.time_scaling, params.length_m, params.cruise_speed_mps,
                          self.full_length_m, self.full_speed_kn * KNOT)


@dataclass
class TestResult:
    spec: ManeuverSpec
    frame: Any  # pandas DataFrame, schema columns (clean)
    metrics: dict[str, Any]
    duration_s: float
    scheduled_s: float
    extra: dict[str, Any] = field(default_factory=dict)

    __test__ = False


def run_campaign(params: VehicleParams, specs: list[ManeuverSpec],
                 settings: CampaignSettings) -> tuple[list[TestResult], dict[str, Any]]:
    """Simulate every test from the trimmed straight run; return results and campaign facts."""
    import pandas as pd

    if not specs:
        raise ValueError("maneuvers.tests is empty: nothing to simulate")
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"maneuvers.tests: duplicate names {sorted({n for n in names if names.count(n) > 1})}")
    model = FossenModel(params)
    scale = settings.time_scale(params)
    rate = params.rudder_rate_rad_s(scale)
    scheduled = [s.duration(scale) for s in specs]
    theta = model.theta
    batch = ManeuverBatch(specs, scheduled, response_sign=[np.sign(theta["Nuudr"]), np.sign(theta["Muuds"])],
                          approach_s=settings.approach_s, min_reversals=settings.min_reversals,
                          min_heading_change_deg=settings.min_heading_change_deg,
                          max_duration_s=settings.max_duration_s)
    x0 = np.tile(trim_state(model, settings.initial_depth_m, settings.settle_s),
                 (len(specs), 1))
    dt = 1.0 / settings.sample_rate_hz
    traj = integrate(model, x0, batch, settings.max_duration_s + settings.approach_s, dt,
                     settings.max_step_s, rate=rate, limit=params.rudder_max_rad, done=batch.done)
    results = []
    for i, spec in enumerate(specs):
        end = batch.end_time[i] if np.isfinite(batch.end_time[i]) else traj.t[-1]
        n = int(round(end / dt)) + 1
        data = {"t": traj.t[:n]}
        for j, col in enumerate(STATE):
            data[col] = traj.states[i, :n, j]
        data["delta1"] = traj.fins[i, :n, 0]
        data["delta2"] = traj.fins[i, :n, 1]
        data["n"] = np.full(n, model.n_rps)
        frame = pd.DataFrame(data)
        metrics = maneuver_metrics(frame, spec.kind, spec.check_deg)
        check_shows_enough(spec, metrics, settings.min_reversals, settings.min_heading_change_deg)
        results.append(TestResult(spec, frame, metrics, float(data["t"][-1]), scheduled[i],
                                  extra={"reversal_times_s": list(batch.reversal_times[i])}))
    facts = {"time_scale": scale, "rudder_rate_deg_s": float(np.rad2deg(rate)),
             "rudder_max_deg": float(params.actuators["max_deg"]), "propeller_rps": model.n_rps,
             "trim_state": dict(zip(STATE, x0[0].tolist(), strict=True)),
             "simulated_s": float(sum(r.duration_s for r in results))}
    return results, facts


def noisy_copy(frame, noise_cfg, rng: np.random.Generator):
    """The measured version of a clean table: noise on the state columns; t, fins and n stay exact."""
    dt = float(np.median(np.diff(frame["t"].to_numpy())))
    cols = {c: frame[c].to_numpy(dtype=float, copy=True) for c in STATE}
    noisy = add_noise(cols, dt, dict(noise_cfg.get("white_std", {}) or {}),
                      dict(noise_cfg.get("colored_std", {}) or {}),
                      float(noise_cfg.get("colored_tau_s", 2.0)), rng)
    out = frame.copy()
    for c, values in noisy.items():
        out[c] = values
    return out
