"""Variant pickers: profile, algorithm, weights, radius and the algorithm's own parameters,
generated from the registry's declarations."""

from __future__ import annotations

from typing import Any

from textual import on
from textual.app import ComposeResult
from textual.containers import VerticalScroll
from textual.message import Message
from textual.validation import Function
from textual.widget import Widget
from textual.widgets import Input, Label, Select

from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, parameters_of
from faceinspect.algorithms.context import DISCONTINUITIES
from faceinspect.engine.variant import Variant
from faceinspect.io.setup import Radius


def valid_radius(text: str) -> bool:
    try:
        Radius.parse(text)
    except ValueError:
        return False
    return True


class Pickers(VerticalScroll):
    """Left column. Posts ``ProfilePicked`` when the user picks another profile and
    ``VariantPicked`` when the pickers describe another variant; values the app shows
    (``show_profile``, ``show_variant``) post neither."""

    class ProfilePicked(Message):
        def __init__(self, profile: str) -> None:
            self.profile = profile
            super().__init__()

    class VariantPicked(Message):
        def __init__(self, values: dict[str, Any]) -> None:
            self.values = values  # the keyword arguments of ``Session.profile_variant``
            super().__init__()

    def __init__(self, profiles: list[str], *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.profiles = profiles
        # the profile on show (the select's first, until the app shows the one it loads): its change event is no pick
        self._shown_profile: str | None = profiles[0] if profiles else None
        # What the pickers last described, as shown by the app or picked by the user. A change
        # event is a pick only if it leaves the pickers describing something else: the events
        # that setting a value posts (at mount, and when the app shows a variant) arrive later,
        # in no order tied to a refresh or to the profile's loading, and must not re-run the
        # shown variant. Until the app shows one, the pickers describe nothing to change.
        self._described: dict[str, Any] | None = None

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

    def show_profile(self, profile: str) -> None:
        self._shown_profile = profile
        select: Select[str] = self.query_one("#profile", Select)
        if select.value != profile:
            select.value = profile

    async def show_variant(self, variant: Variant) -> None:
        """Set the pickers to a loaded profile's variant; their change events are not picks."""
        self.query_one("#algorithm", Select).value = variant.algorithm
        self.query_one("#weights", Select).value = variant.weights
        self.query_one("#discontinuity", Select).value = variant.discontinuity
        self.query_one("#radius", Input).value = "" if variant.radius is None else str(variant.radius)
        await self.show_parameters(variant.algorithm, variant.param_values())
        self._described = self.values()

    @on(Select.Changed, "#profile")
    def _profile_changed(self, event: Select.Changed) -> None:
        event.stop()
        if event.value != event.select.value:
            return  # a change event that arrives after a newer change (set at mount, then picked)
        if event.value != Select.BLANK and event.value != self._shown_profile:
            self._shown_profile = str(event.value)
            self.post_message(self.ProfilePicked(str(event.value)))

    @on(Select.Changed, "#algorithm")
    async def _algorithm_changed(self, event: Select.Changed) -> None:
        event.stop()
        if self._described is None or event.value == self._described["algorithm"] == self.values()["algorithm"]:
            return  # nothing shown yet, or the shown algorithm, whose parameters are on show already
        await self.show_parameters(str(event.value))
        self._picked()

    @on(Select.Changed, "#weights")
    @on(Select.Changed, "#discontinuity")
    @on(Select.Changed, ".param")
    def _select_changed(self, event: Select.Changed) -> None:
        event.stop()
        self._picked()

    @on(Input.Submitted, "#radius")
    @on(Input.Submitted, ".param")
    def _input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        if event.validation_result is not None and not event.validation_result.is_valid:
            self.notify(f"{event.input.id}: {'; '.join(event.validation_result.failure_descriptions)}",
                        severity="error", title="input")
            return
        self._picked()

    def _picked(self) -> None:
        values = self.values()
        if self._described is None or values == self._described:
            return
        if values["weights"] != "none" and not values["radius"]:
            self.notify("weights need a radius: type one (e.g. 10 or 50%) and press Enter", title="radius", severity="warning")
            return
        self._described = values
        self.post_message(self.VariantPicked(values))

    async def show_parameters(self, algorithm: str, values: dict[str, Any] | None = None) -> None:
        box = self.query_one("#params", VerticalScroll)
        await box.remove_children()  # before mounting widgets with the same ids
        widgets: list[Widget] = []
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

    def values(self) -> dict[str, Any]:
        algorithm = str(self.query_one("#algorithm", Select).value)
        weights = self.query_one("#weights", Select).value if REGISTRY[algorithm].weightable else "none"
        radius = self.query_one("#radius", Input).value.strip() or None
        params: dict[str, Any] = {}
        for widget in self.query(".param"):
            assert isinstance(widget, (Input, Select)) and widget.id is not None
            params[widget.id.removeprefix("param-")] = widget.value
        discontinuity = self.query_one("#discontinuity", Select).value
        return {"algorithm": algorithm, "weights": weights, "radius": radius, "params": params,
                "discontinuity": discontinuity}
