"""The words of finroll's reports, each explained once (the report's Glossary section and the
docs page ``docs/glossary.md`` list the same entries; a test keeps them equal)."""

from __future__ import annotations

__all__ = ["GLOSSARY", "add_glossary_section", "glossary_markdown"]

#: term -> what it means, with its unit and where it comes from.
GLOSSARY: dict[str, str] = {
    "alpha_m": "the mechanical fin angle [deg]: where the fin actually is (it follows the "
    "command alpha_c through the actuator, within its angle limit alpha_sat and slew limit).",
    "alpha_e": "the effective angle of attack of the fin [deg]: the fin angle plus the flow "
    "angle its roll motion adds (the fin at r from the roll axis moving at p r against the "
    "ship's speed U); the lift follows alpha_e, and stalls beyond the stall limit.",
    "stall share": "the share of samples (0 to 1) with |alpha_e| above the stall limit "
    "alpha_stall, where the fin loses lift.",
    "at fin limit": "the share of samples [%] with the fin at its angle limit alpha_sat: "
    "the controller asks for more fin than there is.",
    "at rate limit": "the share of steps [%] in which the fin moves at its slew limit.",
    "roll reduction (RR)": "100 (1 - std(phi) / std(phi_passive)) [%] after the transient, "
    "on the same waves: how much of the passive roll's standard deviation a controller "
    "takes off (negative: it adds roll).",
    "after transient": "from t = transient_s on (the scenario's), when the start-up has "
    "died out; the RMS, std and reductions are taken there.",
    "fin-authority bound": "the most roll reduction any controller can get with these "
    "fins: on a regular wave (4/pi) M_fin / tau0, on any sea 100 max|H| M_fin / "
    "std(phi_passive) (finroll.simulation.authority). Below 25 % the fins lack authority.",
    "step p50, step p95": "the median and 95th percentile wall time of one controller step "
    "[ms], harness clock (estimation and the controller).",
    "solver p50": "the median time the controller's solver reports for itself [ms].",
    "deadline misses": "the steps whose wall time exceeded the sample time Ts: a real-time "
    "controller would have been late.",
    "failed steps": "steps whose solver was infeasible or failed, where the controller "
    "applied its documented fallback command.",
    "stopped_early": "1 when the run did not go to its end (failed, capsized or diverged); "
    "called error before issue 25.",
    "MSI": "motion sickness incidence [%]: the share of people who would vomit within 2 h "
    "at the deck edge (O'Hanlon and McCauley, roll-induced only).",
    "rho": "the effort knob of an optimal controller: R is multiplied by rho, so a larger "
    "rho uses less fin (docs: Weights and effort knobs).",
    "Bryson": "Bryson's rule: each weight is 1 / (the largest acceptable value)^2 of its "
    "state or input, finroll's default weights.",
    "passive": "the fins held at zero: the reference every roll reduction is measured "
    "against, run first on the same waves.",
    "heading-pid": "the container ship's heading autopilot alone (the rudder keeps the "
    "course, fins held at zero): the reference every roll reduction on that ship is "
    "measured against, run first on the same waves.",
}


def glossary_markdown() -> str:
    """The glossary as a Markdown definition list (what docs/glossary.md holds)."""
    return "\n".join(f"- **{term}**: {text}" for term, text in GLOSSARY.items()) + "\n"


def add_glossary_section(doc: object) -> None:
    """Add a "Glossary" section (a bulleted list) to a :class:`~.document.Document`."""
    doc.heading("Glossary")  # type: ignore[attr-defined]
    doc.bullets([f"{term}: {text}" for term, text in GLOSSARY.items()])  # type: ignore[attr-defined]
