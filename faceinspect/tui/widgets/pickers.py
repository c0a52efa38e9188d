"""Variant pickers: profile, algorithm, weights, radius and the algorithm's own parameters,
generated from the registry's declarations."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import VerticalScroll
from textual.validation import Function
from textual.widgets import Input, Label, Select

from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, parameters_of
from faceinspect.algorithms.context import DISCONTINUITIES
from faceinspect.io.setup import Radius


def valid_radius(text: str) -> bool:
    try:
        Radius.parse(text)
    except ValueError:
        return False
    return True


class Pickers(VerticalScroll):
    """Left column. Emits the standard Select.Changed / Input.Submitted messages; the app
    reads ``values()``."""

    def __init__(self, profiles: list[str], **kwargs) -> None:
        super().__init__(**kwargs)
        self.profiles = profiles

    def compose(self) -> ComposeResult:
        yield Label("profile")
        yield Select([(p, p) for p in self.profiles], allow_blank=not self.profiles, id="profile", compact=True)
        yield Label("algorithm")
        yield Select([(name, name) for name in REGISTRY], allow_blank=False, id="algorithm", value="barycentrics2", compact=True)
        yield Label("weights")
        yield Select([(w, w) for w in WEIGHT_SYSTEMS], allow_blank=False, id="weights", value="none", compact=True)
        yield Label("discontinuity")
        yield Select([(d, d) for d in DISCONTINUITIES], allow_blank=False, id="discontinuity", value="geodesic", compact=True)
        yield Label("radius (mm or N%)")
        yield Input(placeholder="e.g. 10 or 50%", id="radius", validators=[Function(valid_radius, "a number, optionally with %")],
                    compact=True)
        yield Label("parameters", id="params-title")
        yield VerticalScroll(id="params")

    async def show_parameters(self, algorithm: str, values: dict | None = None) -> None:
        box = self.query_one("#params", VerticalScroll)
        await box.remove_children()  # before mounting widgets with the same ids
        widgets = []
        for p in parameters_of(algorithm):
            current = (values or {}).get(p.name, p.default)
            widgets.append(Label(f"{p.name}", classes="param-label"))
            if p.choices:
                widgets.append(Select([(c, c) for c in p.choices], allow_blank=False, value=current,
                                      id=f"param-{p.name}", classes="param", compact=True, tooltip=p.help))
            else:
                widgets.append(Input(str(current), id=f"param-{p.name}", classes="param", compact=True, tooltip=p.help))
        if widgets:
            await box.mount(*widgets)
        self.query_one("#weights", Select).disabled = not REGISTRY[algorithm].weightable

    def values(self) -> dict:
        algorithm = self.query_one("#algorithm", Select).value
        weights = self.query_one("#weights", Select).value if REGISTRY[algorithm].weightable else "none"
        radius = self.query_one("#radius", Input).value.strip() or None
        params = {}
        for widget in self.query(".param"):
            name = widget.id.removeprefix("param-")
            params[name] = widget.value
        discontinuity = self.query_one("#discontinuity", Select).value
        return {"algorithm": algorithm, "weights": weights, "radius": radius, "params": params,
                "discontinuity": discontinuity}
