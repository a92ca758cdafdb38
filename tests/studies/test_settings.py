"""The templates' parameters build their studies' settings objects (issue #23 item 2), cheaply, without computing:
each run of runs.yml (the template's parameters cell with what the run injects) gives settings its class accepts,
and every field of the settings is a parameter of the template (but the listed ones, left at their defaults), so a
renamed field or parameter fails here rather than in ``make book``."""
from __future__ import annotations

import dataclasses

import pytest
import yaml

from beltvib.studies import correction, damping, maps, material_law, paper, pde_claims, reach
from bookrun.runs import REPO_ROOT
from bookrun.templates import template_parameters


def _map_settings(p):
    """As notebooks/validity_maps.md builds them (its parameters are named for the page)."""
    return maps.MapSettings(p["Ee_values"], p["Ev_values"], p["forcing_scales"], gamma_span=(p["gamma_min"],
                            p["gamma_max"]), hb_modes=p["hb_modes"], hb_harmonics=p["hb_harmonics"],
                            mm_order=p["mm_order"], n_gamma=p["n_gamma"],
                            hb_refine=(p["refine_modes"], p["refine_harmonics"]), ref_tol=p["ref_tol"])


def _slope_settings(p):
    """As notebooks/reach.md builds them (the point comparisons' levels are named point_* there)."""
    return reach.SlopeSettings(p["Ee"], p["Ev"], p["conventions"], p["e1"], p["r1"], p["deltas"], p["scales"],
                               p["cancel_delta"], p["point_hb_levels"], p["point_hb_rtol"], p["point_M_levels"],
                               p["point_M_rtol"], p["slope_tol"])


#: template -> (settings class, fields the template leaves at their defaults, how the notebook builds them or None:
#: the fields by name)
CASES = {
    "first_order_correction.md": (correction.CorrectionSettings, set(), None),
    "viscoelastic_damping.md": (damping.ViscoelasticSettings, set(), None),
    "material_law.md": (material_law.MaterialLawSettings, {"agree_factor"}, None),
    "fig2_moon_wickert.md": (paper.Fig2Settings, set(), None),
    "fig3_full_vs_quasistatic.md": (paper.Fig3Settings, set(), None),
    "paper_by_the_pde.md": (pde_claims.PaperByThePDESettings, set(), None),
    "validity_maps.md": (maps.MapSettings, None, _map_settings),
    "reach.md": (reach.SlopeSettings, None, _slope_settings),
}


def _runs():
    runs = yaml.safe_load((REPO_ROOT / "runs.yml").read_text(encoding="utf-8"))["runs"]
    return [(r["name"], r["template"].removeprefix("notebooks/"), r.get("parameters") or {}) for r in runs
            if r["template"].removeprefix("notebooks/") in CASES]


def test_every_case_has_a_run():
    assert {t for _, t, _ in _runs()} == set(CASES)


@pytest.mark.parametrize("name, template, injected", _runs(), ids=[r[0] for r in _runs()])
def test_each_run_builds_valid_settings_from_its_parameters(name, template, injected):
    cls, defaulted, build = CASES[template]
    params = {**template_parameters(REPO_ROOT / "notebooks" / template), **injected}
    if build is not None:
        settings = build(params)
    else:
        fields = [f.name for f in dataclasses.fields(cls)]
        missing = {f for f in fields if f not in params}
        assert missing == defaulted, f"{template}: fields {sorted(missing)} are not parameters of the template"
        settings = cls(**{f: params[f] for f in fields if f in params})
    assert isinstance(settings, cls)
    for key, value in injected.items():
        if hasattr(settings, key):
            assert getattr(settings, key) == value, (name, key)


def test_the_settings_are_frozen():
    s = paper.Fig3Settings([400.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.n_gamma = 3
