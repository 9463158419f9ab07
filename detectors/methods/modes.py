"""The `mode` parameter shared by the classic methods: "scaled" (the default the leaderboard runs, with
parameters suited to its frames) or "reference" (the algorithm exactly as its paper and its public
reference implementation specify, with the paper's parameters; `results/reference_modes.md`).

Mode "reference" sets the parameters in the class's `REFERENCE` to the paper's values and leaves those in
`UNUSED_BY_REFERENCE` out (giving one of either is an error), so a reference run records what it used. The default mode is left out of the
recorded parameters, so records of the default runs are unchanged.
"""
from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field, model_serializer, model_validator

from detectors.registry import Params

Mode = Literal["scaled", "reference"]


def mode_field() -> Any:
    """The `mode` field, declared last in each parameter class (`mode: Mode = mode_field()`)."""
    return Field("scaled", description="'scaled' (the benchmark's default) or 'reference' (the paper's algorithm and parameters)")


class ModeParams(Params):
    """Parameters with a `mode` field (declared last by each subclass); `REFERENCE` maps the fields that
    mode "reference" fixes to their paper values."""

    REFERENCE: ClassVar[dict[str, Any]] = {}
    UNUSED_BY_REFERENCE: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="before")
    @classmethod
    def _reference_values(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("mode") == "reference":
            given = [name for name in (*cls.REFERENCE, *cls.UNUSED_BY_REFERENCE) if name in data]
            if given:
                raise ValueError(f"{', '.join(given)}: only for mode 'scaled' (mode 'reference' fixes them to the paper's or has no use for them)")
            data = {**data, **cls.REFERENCE}
        return data

    @model_serializer(mode="wrap")
    def _omit_default_mode(self, handler: Any) -> dict[str, Any]:
        data = handler(self)
        unrecorded = ("mode",) if getattr(self, "mode", "scaled") == "scaled" else self.UNUSED_BY_REFERENCE
        for name in unrecorded:
            data.pop(name, None)
        return data
