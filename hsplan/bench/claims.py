"""The paper's qualitative claims, checked on a bench's runs (``hsplan bench --claims``).

Entries are recognised by planner and overrides, not by label: ``harmonious`` without
ablation overrides (the multi-goal one where there are several), ``decoupled``, ``coupled``
(one goal), and for the ablation ``harmonious`` with ``knn: original`` or a ``volume_scale``.
Problems are recognised by the scene names of the bundled six (``p1_...`` to ``p6_...``).
A claim compares medians over the trials; an unsolved run counts as infinitely slow and
costly. Costs are the planners' own (``raw_cost``), before simplification, as in the paper. A claim whose entries or scenes are not in the bench is reported as not tested.
A bench with ``postures`` (Table III) also gets the claims that harmonious is faster and
shorter than decoupled and coupled with every posture, each posture's medians over its trials.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsplan.bench.spec import BenchSpec, Entry


@dataclass(frozen=True)
class Claim:
    text: str
    held: bool | None  #: None: the bench cannot test it
    numbers: str


def _problem(scene: str) -> int | None:
    stem = Path(scene).stem
    if len(stem) > 2 and stem[0] == "p" and stem[1].isdigit() and stem[2] == "_":
        return int(stem[1])
    return None


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else math.inf


def _stat(records: list[dict[str, Any]], scene: str, label: str, key: str) -> float:
    runs = [r for r in records if r["scene"] == scene and r["entry"] == label]
    return _median(
        [
            float(r[key]) if r.get("status") == "SUCCESS" and r.get(key) is not None else math.inf
            for r in runs
        ]
    )


def _find(spec: BenchSpec, planner: str, **wanted: Any) -> Entry | None:
    """The first entry running ``planner`` whose overrides match ``wanted`` (a value of None:
    the key must be absent)."""
    for entry in spec.entries:
        if entry.planner != planner:
            continue
        if all(entry.set.get(k) == v for k, v in wanted.items()):
            return entry
    return None


def _ours(spec: BenchSpec) -> Entry | None:
    plain = [
        e
        for e in spec.entries
        if e.planner == "harmonious" and not ({"knn", "volume_scale"} & set(e.set))
    ]
    multi = [e for e in plain if e.set.get("goals", "multi") == "multi"]
    found = multi or plain
    return found[0] if found else None


def _fmt(value: float) -> str:
    return "unsolved" if not math.isfinite(value) else f"{value:.2f}"


def check_claims(spec: BenchSpec, records: list[dict[str, Any]]) -> list[Claim]:
    ours = _ours(spec)
    decoupled = _find(spec, "decoupled")
    coupled = next(
        (e for e in spec.entries if e.planner == "coupled" and e.set.get("goals") != "multi"),
        None,
    )
    problems = {_problem(s): s for s in spec.scenes if _problem(s) is not None}
    claims = [
        _compare(
            records,
            problems,
            ours,
            decoupled,
            "initial_solution_time",
            [3, 4, 5, 6],
            "faster to a first solution than decoupled on problems 3-6",
        ),
        _compare(
            records,
            problems,
            ours,
            coupled,
            "initial_solution_time",
            [1, 2, 3, 4, 5, 6],
            "faster to a first solution than coupled on every problem",
        ),
        _fails(records, problems, decoupled),
        _compare(
            records,
            problems,
            ours,
            decoupled,
            "raw_cost",
            [1, 2, 3, 4, 5],
            "lower final cost than decoupled",
        ),
        _compare(
            records,
            problems,
            ours,
            coupled,
            "raw_cost",
            [1, 2, 3, 4, 5, 6],
            "lower final cost than coupled",
        ),
    ]
    claims += _ablation(spec, records, problems.get(4))
    if spec.postures:
        others = [e for e in (decoupled, coupled) if e is not None]
        claims += [
            _every_posture(spec, records, ours, others, "initial_solution_time", "sooner"),
            _every_posture(spec, records, ours, others, "raw_cost", "at a lower final cost"),
        ]
    return claims


def _every_posture(
    spec: BenchSpec,
    records: list[dict[str, Any]],
    ours: Entry | None,
    others: list[Entry],
    key: str,
    how: str,
) -> Claim:
    """Table III: with each posture of each scene, harmonious's median beats every other's."""
    names = " and ".join(e.planner for e in others) or "the baselines"
    text = f"harmonious solves {how} than {names} with every predefined posture (Table III)"
    if ours is None or not others:
        return Claim(text, None, "the bench lacks harmonious, decoupled or coupled")
    parts, held = [], True
    for scene, postures in spec.postures.items():
        for i in range(len(postures)):
            runs = [r for r in records if r["scene"] == scene and r.get("posture") == i]
            a = _stat(runs, scene, ours.label, key)
            losses = [e.label for e in others if not _beats(a, _stat(runs, scene, e.label, key))]
            held &= not losses
            if losses:
                parts.append(
                    f"{Path(scene).stem} posture {i}: {_fmt(a)}, not ahead of "
                    + ", ".join(
                        f"{label} {_fmt(_stat(runs, scene, label, key))}" for label in losses
                    )
                )
    count = sum(len(p) for p in spec.postures.values())
    numbers = f"median {key.replace('_', ' ')} per posture, {count} postures: "
    return Claim(text, held, numbers + ("; ".join(parts) if parts else "ahead with every one"))


def _beats(a: float, b: float) -> bool:
    """Lower, or solved where the other is not."""
    return a < b or (not math.isfinite(b) and math.isfinite(a))


def _compare(
    records: list[dict[str, Any]],
    problems: dict[int | None, str],
    ours: Entry | None,
    other: Entry | None,
    key: str,
    wanted: list[int],
    text: str,
) -> Claim:
    text = f"harmonious {text}"
    scenes = [problems[p] for p in wanted if p in problems]
    if ours is None or other is None or not scenes:
        return Claim(text, None, "the bench lacks the entries or problems")
    parts, held = [], True
    for scene in scenes:
        a = _stat(records, scene, ours.label, key)
        b = _stat(records, scene, other.label, key)
        won = _beats(a, b)
        held &= won
        parts.append(f"{Path(scene).stem} {_fmt(a)} vs {_fmt(b)}{'' if won else ' (no)'}")
    return Claim(
        text,
        held,
        f"median {key.replace('_', ' ')} {ours.label} vs {other.label}: " + "; ".join(parts),
    )


def _fails(
    records: list[dict[str, Any]], problems: dict[int | None, str], decoupled: Entry | None
) -> Claim:
    text = "decoupled fails problem 6"
    if decoupled is None or 6 not in problems:
        return Claim(text, None, "the bench lacks decoupled or problem 6")
    runs = [r for r in records if r["scene"] == problems[6] and r["entry"] == decoupled.label]
    solved = sum(r.get("status") == "SUCCESS" for r in runs)
    stages = sorted(
        {
            str(r.get("message", "")).split(" failed")[0]
            for r in runs
            if r.get("status") != "SUCCESS"
        }
    )
    return Claim(
        text, solved == 0 and bool(runs), f"{solved}/{len(runs)} solved; {', '.join(stages)}"
    )


def _ablation(spec: BenchSpec, records: list[dict[str, Any]], p4: str | None) -> list[Claim]:
    knn_text = (
        "region-specific k-NN beats original k-NN on problem 4 (time-outs, initial time, cost)"
    )
    vol_text = "volume scale 0.2 and 5 both worse than 1 on problem 4 (final cost)"
    base = next(
        (
            e
            for e in spec.entries
            if e.planner == "harmonious" and "knn" not in e.set and "volume_scale" not in e.set
        ),
        None,
    )
    original = next((e for e in spec.entries if e.set.get("knn") == "original"), None)
    small = next((e for e in spec.entries if e.set.get("volume_scale") == 0.2), None)
    large = next((e for e in spec.entries if e.set.get("volume_scale") == 5), None)
    out = []
    if p4 is None or base is None or original is None:
        out.append(Claim(knn_text, None, "the bench lacks problem 4 or the k-NN entries"))
    else:

        def timeouts(label: str) -> int:
            return sum(
                r.get("status") != "SUCCESS"
                for r in records
                if r["scene"] == p4 and r["entry"] == label
            )

        a_t, b_t = timeouts(base.label), timeouts(original.label)
        a_i = _stat(records, p4, base.label, "initial_solution_time")
        b_i = _stat(records, p4, original.label, "initial_solution_time")
        a_c = _stat(records, p4, base.label, "raw_cost")
        b_c = _stat(records, p4, original.label, "raw_cost")
        held = a_t <= b_t and a_i <= b_i and a_c <= b_c
        out.append(
            Claim(
                knn_text,
                held,
                f"time-outs {a_t} vs {b_t}, median initial {_fmt(a_i)} vs {_fmt(b_i)} s, "
                f"median cost {_fmt(a_c)} vs {_fmt(b_c)} ({base.label} vs {original.label})",
            )
        )
    if p4 is None or base is None or small is None or large is None:
        out.append(Claim(vol_text, None, "the bench lacks problem 4 or the volume entries"))
    else:
        one = _stat(records, p4, base.label, "raw_cost")
        s = _stat(records, p4, small.label, "raw_cost")
        big = _stat(records, p4, large.label, "raw_cost")
        out.append(
            Claim(
                vol_text,
                s > one and big > one,
                f"median final cost 0.2x {_fmt(s)}, 1x {_fmt(one)}, 5x {_fmt(big)}",
            )
        )
    return out
