"""Which plan to deploy when the inputs are uncertain, and what to tell the user.

SPEC's rule (fewest modules that hold every screw, then the best worst screw,
then the COM margin) applied to the robust verdicts: the fewest modules whose
worst case holds every screw. A plan that holds only at the nominal point is
not worth its saved module: the messages say so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vacfix.robust.worst import RobustAssessment


@dataclass(frozen=True)
class RobustChoice:
    """The robust plan's n and the sentences for the plan's warnings and summary."""

    n: int | None
    """Fewest modules whose worst case holds every screw; else the n with the best worst case (None: nothing found)."""
    robust: bool
    """The chosen configuration holds every screw over the whole set."""
    messages: tuple[str, ...] = field(default_factory=tuple)
    """What the user should know, most important first."""


def choose_robust(by_n: dict[int, RobustAssessment | None], nominal_n: int | None = None) -> RobustChoice:
    """The robust choice among the best configuration of each n, judged against the nominal plan's n.

    Args:
        by_n: each n's configuration assessed over the set (for the nominal plan: its own configurations; for
            ``--robust``: the robust search's), None where no configuration is admissible.
        nominal_n: the n the nominal plan chose, to say whether it is robust.
    """
    found = {n: a for n, a in by_n.items() if a is not None}
    if not found:
        return RobustChoice(None, False, ("no configuration to assess over the uncertainty set",))
    holding = sorted(n for n, a in found.items() if a.holds_worst)
    msgs: list[str] = []
    nominal = found.get(nominal_n) if nominal_n is not None else None
    if holding:
        n = holding[0]
        if nominal is not None and nominal_n is not None and not nominal.holds_worst:
            fewer = "fewer modules are not worth a plan that fails within the tolerances" if n > nominal_n else "it is the robust plan"
            msgs.append(f"the {nominal_n}-module plan {'holds only at the nominal point' if nominal.holds_nominal else 'does not hold'}: "
                        f"{nominal.message(nominal_n)}; use {n} modules, which hold every screw over the whole uncertainty set "
                        f"(worst screw {found[n].worst_n:.2f} N): {fewer}")
        elif nominal is not None and nominal_n == n:
            msgs.append(f"the plan is robust: {found[n].message(n)}")
        else:
            msgs.append(found[n].message(n))
        return RobustChoice(n, True, tuple(msgs))
    n = max(found, key=lambda k: (found[k].worst_n, -k))
    msgs.append(f"no configuration of {min(found)}-{max(found)} modules holds every screw over the uncertainty set "
                f"({found[n].uncertainty.describe()}); the most robust: {found[n].message(n)}")
    return RobustChoice(n, False, tuple(msgs))
