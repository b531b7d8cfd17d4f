"""What of a run's scheme is physics, and the check that a simulator is told it.

Two schemes of a study can differ in structure — the positions that carry actuators, the
linkages, the back-up, the channels (role, technology, rated force), the vote, the
stiffnesses, the stand-by's detection delay — and a simulator given the same inputs for both
computes the same result for both: a redundant scheme then ranks like the scheme without
back-up, and nothing says so. :func:`structure` is the part of a run spec that is structure
(``RunSpec.scheme_data`` without its names and labels, and the failure's
``detection_delay_s``); :func:`check_schemes_told_apart` refuses, in one line naming the two
schemes and what differs, a campaign in which a simulator would be given identical settings
for two runs of schemes of different structure.

A simulator calls it from its :meth:`~fmea.severity.simulator.Simulator.check_campaign` with
what it gives a run (an FMU's start values and inputs). A source that is given the whole
spec (the ``command`` plugin: its JSON carries ``scheme_data``) or looks results up by the
scheme's id (a recorded table) passes trivially — and says so by calling it too.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from fmea.errors import FmeaInputError
from fmea.severity.simulator import RunSpec

#: The structure of a run, field by field, with the words an error uses for each.
FIELDS = {
    "positions": "actuated positions",
    "linkages": "linkages",
    "backup": "back-up",
    "needed": "channels needed (vote)",
    "channels": "channels",
    "parallel_spring_N_per_m": "parallel spring",
    "bushing_stiffness_N_per_m": "bushing stiffness",
    "passive_stiffness_N_per_m": "passive stiffness",
    "detection_delay_s": "detection delay",
}


def structure(spec: RunSpec) -> dict[str, Any]:
    """What of ``spec``'s scheme (and of its failure: the stand-by's detection delay [s])
    determines the physics, as plain data; names (the scheme's label, the layout's and the
    channels' ids, the linkages' group names) are left out. Stiffnesses in N/m."""
    sd = spec.scheme_data
    return {
        "positions": sorted(sd.get("positions") or []),
        "linkages": sorted(sorted(link.get("positions") or []) for link in sd.get("linkages") or []),
        "backup": sd.get("backup", "none"),
        "needed": int(sd.get("needed", 1) or 1),
        "channels": [
            [c.get("role", "active"), _technology(c), c.get("force_max_kN")] for c in sd.get("channels") or []
        ],
        "parallel_spring_N_per_m": sd.get("parallel_spring_N_per_m") or 0.0,
        "bushing_stiffness_N_per_m": sd.get("bushing_stiffness_N_per_m") or 0.0,
        "passive_stiffness_N_per_m": sd.get("passive_stiffness_N_per_m") or 0.0,
        "detection_delay_s": spec.failure_data.get("detection_delay_s") if spec.failure is not None else None,
    }


def _technology(channel: Mapping[str, Any]) -> Any:
    """A channel's technology: its id, or for one that differs by position the sorted
    ``[position, technology]`` pairs."""
    tech = channel.get("technology")
    if tech is None and channel.get("technology_by_position"):
        return sorted([str(p), str(t)] for p, t in channel["technology_by_position"].items())
    return tech


def _tech_text(tech: Any) -> str:
    if isinstance(tech, list):
        groups: dict[str, list[str]] = {}
        for p, t in tech:
            groups.setdefault(t, []).append(p)
        return "(" + "; ".join(f"{t} at {', '.join(ps)}" for t, ps in groups.items()) + ")"
    return str(tech)


def _shown(name: str, value: Any) -> str:
    """One structure value, short, for an error line."""
    if name == "positions":
        return f"{len(value)}"
    if name == "linkages":
        return f"{len(value)}"
    if name == "channels":
        return (
            " + ".join(
                f"{role} {_tech_text(tech)}" + (f" {force:g} kN" if isinstance(force, (int, float)) else "")
                for role, tech, force in value
            )
            or "none"
        )
    if name == "detection_delay_s":
        return "none" if value is None else f"{value:g} s"
    if name.endswith("_N_per_m"):
        return f"{value:g} N/m"
    return str(value)


def differences(a: RunSpec, b: RunSpec) -> list[str]:
    """How the structures of ``a`` and ``b`` differ, field by field, for people:
    ``back-up (none / redundant)``, ``actuated positions (8 / 4; w1-right only in A1)``."""
    sa, sb = structure(a), structure(b)
    out = []
    for name, words in FIELDS.items():
        if sa[name] == sb[name]:
            continue
        text = f"{words} ({_shown(name, sa[name])} / {_shown(name, sb[name])}"
        if name == "positions":
            only = sorted(set(sa[name]) - set(sb[name]))
            other = sorted(set(sb[name]) - set(sa[name]))
            text += f"; {only[0]} only in {a.scheme}" if only else f"; {other[0]} only in {b.scheme}"
        out.append(text + ")")
    return out


def check_schemes_told_apart(
    specs: Sequence[RunSpec], given: Callable[[RunSpec], Any], *, location: str, mapping: str, remedy: str
) -> None:
    """Refuse a campaign in which two runs of the same failure case, condition, seed,
    irregularity and options have different :func:`structure` — two schemes, or one scheme at
    two detection delays (a sweep) — but the same ``given(spec)`` (plain data: everything the
    simulator is given for the run). One :class:`~fmea.errors.FmeaInputError` at ``location``
    names the two schemes (or runs), what differs between them, that ``mapping`` passes none of
    it, and ``remedy``."""
    seen: dict[tuple[Any, ...], dict[bytes, RunSpec]] = {}
    for spec in specs:
        context = (spec.failure, spec.condition, spec.seed, spec.irregularity, json.dumps(spec.options, sort_keys=True))
        # a digest, not the text: a campaign of 1000 records has 132 000 specs
        settings = hashlib.sha256(json.dumps(given(spec), sort_keys=True, default=repr).encode()).digest()
        first = seen.setdefault(context, {}).setdefault(settings, spec)
        if first is spec:
            continue
        diff = differences(first, spec)
        if diff:  # two schemes, or two runs of one scheme at two detection delays (a sweep)
            same = first.scheme == spec.scheme
            who = f"runs of scheme {spec.scheme}" if same else f"schemes {first.scheme} and {spec.scheme}"
            runs = f"run {spec.label}, both" if same else f"run {first.label} and run {spec.label}"
            raise FmeaInputError(
                location,
                f"{who} differ in {', '.join(diff)}, but {mapping} passes none of it: both "
                f"get the same values ({runs}) and would get the same severity; {remedy}",
            )
