"""A fleet too large for one machine, split by group onto a ``dask.distributed`` cluster.

:func:`run_fleet` cuts a fleet into one sub-fleet per group, runs :func:`eaplan.fleet_simulate`
on each (on the workers of a Dask client, or serially), and gathers one report. Each sub-fleet
keeps every table of the fleet but its own group, with ``[fleet] tail_offset`` set to the tails
before that group, so the pack-to-pack variation (keyed by a tail's place in the whole fleet)
draws the same packs. The result equals ``eaplan.fleet_simulate`` of the whole fleet exactly when
no two groups share a pack type (a battery name with its capacity): the spares pool of a pack
type couples the groups that use it, so such groups are kept in one part.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from os import PathLike
from typing import Any

import numpy as np

import eaplan

_ADDITIVE = (
    "tails", "flights", "flights_lost", "distance_km", "flight_hours", "packs_bought",
    "replacements", "energy_kwh", "cost_usd", "lost_usd", "residual_value_usd", "npv_usd",
    "annualised_cost_usd",
)


def _as_dict(config: Mapping[str, Any] | str | PathLike[str]) -> dict[str, Any]:
    if isinstance(config, Mapping):
        return dict(config)
    with open(config, "rb") as f:
        return tomllib.load(f)


def split_fleet(config: Mapping[str, Any] | str | PathLike[str]) -> list[dict[str, Any]]:
    """The sub-fleets of ``config`` (a dict or a fleet TOML path): one per set of groups that
    share a pack type, in file order, each with its ``tail_offset``."""
    fleet = _as_dict(config)
    groups = list(fleet.get("group", []))
    if not groups:
        raise ValueError("invalid group: a fleet needs at least one [[group]]")
    default_cap = fleet.get("battery", {}).get("capacity_ah")
    types = {t.get("name"): t for t in fleet.get("battery_type", [])}

    def pack_type(g: Mapping[str, Any]) -> tuple[Any, Any]:
        # a battery type's capacity, else the group's, else [battery]'s
        cap = types.get(g.get("battery"), {}).get("capacity_ah", g.get("capacity_ah", default_cap))
        return (g.get("battery"), cap)

    # Union the groups that share a pack type (their spares pool couples them).
    parts: list[list[int]] = []
    owner: dict[tuple[Any, Any], int] = {}
    for i, g in enumerate(groups):
        t = pack_type(g)
        if t in owner:
            parts[owner[t]].append(i)
        else:
            owner[t] = len(parts)
            parts.append([i])
    subs = []
    for members in parts:
        if members != list(range(members[0], members[-1] + 1)):
            # Groups sharing a pool are not adjacent: keep the fleet whole (tails keep order).
            return [fleet]
        offset = sum(int(groups[j]["tails"]) for j in range(members[0]))
        sub = dict(fleet)
        sub["group"] = [groups[j] for j in members]
        sub["fleet"] = dict(fleet.get("fleet", {}), tail_offset=offset)
        subs.append(sub)
    return subs


def _concat(tables: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {k: np.concatenate([t[k] for t in tables]) for k in tables[0]}


def gather_fleet(reports: list[dict[str, Any]]) -> dict[str, Any]:
    """One report from the reports of the sub-fleets of :func:`split_fleet`, in order."""
    if len(reports) == 1:
        return reports[0]
    summary = {k: reports[0]["summary"][k] for k in reports[0]["summary"]}
    for k in _ADDITIVE:
        summary[k] = sum(r["summary"][k] for r in reports)
    net = summary["cost_usd"] - summary["residual_value_usd"]
    km = summary["distance_km"]
    # As the library: no cost per km for a fleet that flies 0 km (a warning says so).
    if km > 0:
        summary["cost_per_km_usd"] = net / km
    else:
        summary.pop("cost_per_km_usd", None)
    summary["cost_per_flight_usd"] = net / max(summary["flights"], 1)
    summary["cost_per_flight_hour_usd"] = net / summary["flight_hours"]
    years = summary["days"] / 365.0
    if km > 0:
        summary["annualised_cost_per_km_usd"] = summary["annualised_cost_usd"] / (km / years)
    else:
        summary.pop("annualised_cost_per_km_usd", None)
    summary = {k: summary[k] for k in reports[0]["summary"] if k in summary}
    packs = _concat([r["packs"] for r in reports])
    # A pack still in service has no retirement day (NaN).
    retired = ~np.isnan(packs["retired_day"])
    n = int(retired.sum())
    # no pack retired: the mean pack life is undefined (NaN), never 0
    summary["mean_pack_flights"] = float(packs["flights"][retired].mean()) if n else float("nan")
    summary["mean_pack_days"] = (
        float((packs["retired_day"][retired] - packs["installed_day"][retired]).mean())
        if n
        else float("nan")
    )
    cost_split = {
        k: sum(r["cost_split"][k] for r in reports) for k in reports[0]["cost_split"]
    }
    years = reports[0]["per_year"]["year"]
    tails = np.array([r["summary"]["tails"] for r in reports], dtype=float)
    per_year: dict[str, np.ndarray] = {"year": years}
    for k in (
        "flights", "flights_lost", "replacements", "installs", "lost_flights", "orders",
        "deliveries", "retirements",
    ):
        per_year[k] = np.sum([r["per_year"][k] for r in reports], axis=0)
    for k in (
        "distance_km", "capex_usd", "opex_usd", "lost_usd", "cost_usd", "discounted_cost_usd"
    ):
        per_year[k] = np.sum([r["per_year"][k] for r in reports], axis=0)
    # The mean over the tails with a pack in service, weighted by the tails of each part (as
    # before); a part without one (NaN) is left out, and a year without any is NaN.
    soh = np.array([r["per_year"]["mean_soh_end"] for r in reports], dtype=float)
    weight = np.where(np.isnan(soh), 0.0, tails[:, None])
    with np.errstate(invalid="ignore", divide="ignore"):
        per_year["mean_soh_end"] = np.nansum(weight * soh, axis=0) / weight.sum(axis=0)
    lowest = np.array([r["per_year"]["min_soh_end"] for r in reports], dtype=float)
    with np.errstate(invalid="ignore"):
        per_year["min_soh_end"] = np.where(
            np.isnan(lowest).all(axis=0), np.nan, np.nanmin(np.where(np.isnan(lowest), np.inf, lowest), axis=0)
        )
    per_year = {k: per_year[k] for k in reports[0]["per_year"]}
    warnings: list[str] = []
    for r in reports:
        for w in r.get("warnings", []):
            if w not in warnings:
                warnings.append(w)
    return {
        "summary": summary,
        "cost_split": cost_split,
        "per_year": per_year,
        "groups": _concat([r["groups"] for r in reports]),
        "routes": _gather_routes([r["routes"] for r in reports]),
        "packs": packs,
        "tails": _concat([r["tails"] for r in reports]),
        "warnings": warnings,
    }


def _gather_routes(tables: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The route rows of the parts, summed by route (in order of first appearance), the costs
    per km, flight and flight-hour recomputed (NaN where the route flies none)."""
    names: list[str] = []
    for t in tables:
        for r in t["route"]:
            if r not in names:
                names.append(r)
    out: dict[str, Any] = {"route": np.array(names, dtype=object)}
    for k in ("flights", "distance_km", "flight_hours", "energy_kwh", "net_cost_usd"):
        col = np.zeros(len(names), dtype=np.uint64 if k == "flights" else float)
        for t in tables:
            for r, v in zip(t["route"], t[k]):
                col[names.index(r)] += v
        out[k] = col
    with np.errstate(invalid="ignore", divide="ignore"):
        net = out["net_cost_usd"]
        for k, by in (
            ("cost_per_km_usd", out["distance_km"]),
            ("cost_per_flight_usd", out["flights"].astype(float)),
            ("cost_per_flight_hour_usd", out["flight_hours"]),
        ):
            out[k] = np.where(by > 0, net / np.where(by > 0, by, 1.0), np.nan)
    return out


def run_fleet(
    config: Mapping[str, Any] | str | PathLike[str], client: Any = None
) -> dict[str, Any]:
    """:func:`eaplan.fleet_simulate` of ``config``, one sub-fleet per group (see the module
    docs) on the workers of the Dask ``client``, or serially without one."""
    subs = split_fleet(config)
    if client is None:
        reports = [eaplan.fleet_simulate(s) for s in subs]
    else:
        reports = client.gather(client.map(eaplan.fleet_simulate, subs, pure=False))
    return gather_fleet(reports)
