"""Variant pickers: profile, algorithm, weights, radius and the algorithm's own parameters,
generated from the registry's declarations.

A field holds the value of the variant on show unless it is marked: typed into and not yet
applied, its title says so ("Enter applies"). Enter or leaving it (Tab, a click elsewhere)
applies it; Esc puts back the applied value and hands the keys back to the view. A wrong value
is refused: on Enter the field turns red and stays to be mended, on leaving it the applied
value comes back. Fields that change nothing for the chosen weights (the radius without
weights, ``local`` and ``n`` outside their weight system) are disabled."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any, ClassVar

from textual import on
from textual.actions import SkipAction
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import VerticalScroll
from textual.message import Message
from textual.validation import ValidationResult, Validator
from textual.widget import Widget
from textual.widgets import Input, Label, Select

from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, parameters_of
from faceinspect.algorithms.base import COMMON_PARAMETERS, WEIGHT_SYSTEM_PARAMETER
from faceinspect.algorithms.context import DISCONTINUITIES
from faceinspect.engine.variant import Variant, VariantError, check_parameter, check_radius

RADIUS_TITLE = "radius (mm or N%)"


class VariantValue(Validator):
    """A field's check: the variant's own (``engine.variant``), whose reason the field shows as
    the CLI and the setup files show it."""

    def __init__(self, check: Callable[[str], object]) -> None:
        super().__init__()
        self.check = check

    def validate(self, value: str) -> ValidationResult:
        try:
            self.check(value)
        except VariantError as exc:
            return self.failure(exc.reason)
        return self.success()


class Pickers(VerticalScroll):
    """Left column. Posts ``ProfilePicked`` when the user picks another profile and
    ``VariantPicked`` when the pickers describe another variant; values the app shows
    (``show_profile``, ``show_variant``) post neither."""

    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape", "undo_field", "undo the field", show=False)]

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
        self._applied: dict[str, Any] = {}  # id -> value of every field when the pickers last described a variant
        self._titles: dict[str, str] = {}  # id -> the title above the field

    def compose(self) -> ComposeResult:
        yield Label("profile")
        yield Select([(p, p) for p in self.profiles], allow_blank=not self.profiles, id="profile", compact=True)
        yield self._title("algorithm", "algorithm")
        yield Select([(name, name) for name in REGISTRY], allow_blank=False, id="algorithm", value="barycentrics2", compact=True)
        yield self._title("weights", "weights")
        yield Select([(w, w) for w in WEIGHT_SYSTEMS], allow_blank=False, id="weights", value="none", compact=True)
        yield self._title("discontinuity", "discontinuity")
        yield Select([(d, d) for d in DISCONTINUITIES], allow_blank=False, id="discontinuity", value="geodesic", compact=True)
        yield self._title("radius", RADIUS_TITLE)
        yield Input(placeholder="e.g. 10 or 50%", id="radius",
                    validators=[VariantValue(check_radius)],
                    valid_empty=True, validate_on=["submitted"], disabled=True, compact=True)
        yield Label("parameters", id="params-title")
        yield VerticalScroll(id="params")

    def _title(self, field: str, text: str, classes: str | None = None) -> Label:
        self._titles[field] = text
        return Label(text, id=f"title-{field}", classes=classes)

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
        self._enable_fields()
        self._describe(self.values())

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
        if event.select.id == "weights":
            self._enable_fields()
        self._picked()

    @on(Input.Changed, "#radius")
    @on(Input.Changed, ".param")
    def _input_changed(self, event: Input.Changed) -> None:
        event.stop()
        event.input.remove_class("-invalid")  # red marks a refused value until it is edited
        self._mark_pending()

    @on(Input.Submitted, "#radius")
    @on(Input.Submitted, ".param")
    async def _input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        if event.validation_result is not None and not event.validation_result.is_valid:
            self._refused(event.input, event.validation_result.failure_descriptions, kept=False)
            return
        if self._picked():
            await self.run_action("app.focus_view")

    @on(Input.Blurred, "#radius")
    @on(Input.Blurred, ".param")
    def _input_left(self, event: Input.Blurred) -> None:
        """Leaving a field applies it; a wrong value is not kept on screen as if it applied."""
        event.stop()
        field = event.input
        if field.id is None or field.value == self._applied.get(field.id, field.value):
            return
        result = field.validate(field.value)
        field.remove_class("-invalid")  # the applied value comes back: nothing to mend
        if result is not None and not result.is_valid:
            self._refused(field, result.failure_descriptions, kept=True)
            field.value = self._applied[field.id]
            return
        self._picked()

    def _refused(self, field: Input, reasons: list[str], kept: bool) -> None:
        name = "radius" if field.id == "radius" else str(field.id).removeprefix("param-")
        applied = self._applied.get(str(field.id)) or "none"
        self.notify(f"{name}: {'; '.join(reasons)}" + (f"; kept {applied}" if kept else ""),
                    severity="error", title="input")

    def action_undo_field(self) -> None:
        """Esc: the focused field gets its applied value back; the app then focuses the view."""
        field = self.screen.focused
        if isinstance(field, Input) and field.id in self._applied:
            field.value = self._applied[field.id]
            field.remove_class("-invalid")
        raise SkipAction()  # the app's Esc: back to the view

    def _picked(self) -> bool:
        """Post the variant the fields now describe, if it is another; False if they describe none."""
        values = self.values()
        if self._described is None or values == self._described:
            self._mark_pending()
            return True
        if values["weights"] != "none" and not values["radius"]:
            self._mark_pending()
            self.notify("weights need a radius: type one (e.g. 10 or 50%) and press Enter", title="radius", severity="warning")
            self.query_one("#radius", Input).focus()
            return False
        self._describe(values)
        self.post_message(self.VariantPicked(values))
        return True

    def _fields(self) -> list[Input | Select]:
        return [w for w in self.query("Input, Select") if isinstance(w, (Input, Select)) and w.id and w.id != "profile"]

    def _describe(self, values: dict[str, Any]) -> None:
        """The pickers now describe ``values``: every field's value is the applied one."""
        self._described = values
        self._applied = {str(w.id): w.value for w in self._fields()}
        self._mark_pending()

    def _mark_pending(self) -> None:
        """A field whose value is not the applied one says so in its title, a disabled one why."""
        for field in self._fields():
            pending = field.id in self._applied and field.value != self._applied[str(field.id)]
            field.set_class(pending, "-pending")
            for title in self.query(f"#title-{field.id}").results(Label):
                title.update(self._title_text(field, pending))

    def _title_text(self, field: Input | Select, pending: bool) -> str:
        base = self._titles[str(field.id)]
        name = base.split(" (")[0]
        if pending:
            return f"{name}: Enter applies" if isinstance(field, Input) else f"{name}: not applied"
        if field.disabled:
            if field.id == "weights":
                return f"{name} (not taken)"
            system = next((w for w, p in WEIGHT_SYSTEM_PARAMETER.items() if p == name), None)
            return f"{name} ({system or 'weights'} only)"
        return base

    def _enable_fields(self) -> None:
        """Disable the fields the chosen weights ignore (their values stay, for when they apply again)."""
        algorithm = str(self.query_one("#algorithm", Select).value)
        weightable = REGISTRY[algorithm].weightable
        self.query_one("#weights", Select).disabled = not weightable
        weights = self.query_one("#weights", Select).value if weightable else "none"
        self.query_one("#radius", Input).disabled = weights == "none"
        for parameter in COMMON_PARAMETERS if weightable else ():  # otherwise a ``local`` is the algorithm's own
            for field in self.query(f"#param-{parameter.name}"):
                field.disabled = WEIGHT_SYSTEM_PARAMETER.get(str(weights)) != parameter.name
        self._mark_pending()

    async def show_parameters(self, algorithm: str, values: dict[str, Any] | None = None) -> None:
        box = self.query_one("#params", VerticalScroll)
        await box.remove_children()  # before mounting widgets with the same ids
        widgets: list[Widget] = []
        for p in parameters_of(algorithm):
            current = (values or {}).get(p.name, p.default)
            widgets.append(self._title(f"param-{p.name}", p.name, classes="param-label"))
            if p.choices:
                widgets.append(Select([(c, c) for c in p.choices], allow_blank=False, value=current,
                                      id=f"param-{p.name}", classes="param", compact=True, tooltip=p.help))
            else:
                widgets.append(Input(str(current), id=f"param-{p.name}", classes="param", compact=True, tooltip=p.help,
                                     validators=[VariantValue(partial(check_parameter, p))], validate_on=["submitted"]))
        if widgets:
            await box.mount(*widgets)
        self._enable_fields()

    def values(self) -> dict[str, Any]:
        """The variant the fields describe; a disabled field (one the weights ignore) is left out."""
        algorithm = str(self.query_one("#algorithm", Select).value)
        weights = self.query_one("#weights", Select).value if REGISTRY[algorithm].weightable else "none"
        radius_field = self.query_one("#radius", Input)
        radius = None if weights == "none" else radius_field.value.strip() or None
        params: dict[str, Any] = {}
        for widget in self.query(".param"):
            assert isinstance(widget, (Input, Select)) and widget.id is not None
            name = widget.id.removeprefix("param-")
            if widget.disabled:
                continue  # a weight system's parameter that the chosen weights do not read
            params[name] = widget.value
        discontinuity = self.query_one("#discontinuity", Select).value
        return {"algorithm": algorithm, "weights": weights, "radius": radius, "params": params,
                "discontinuity": discontinuity}
