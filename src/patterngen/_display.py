"""How results show themselves: one line for ``repr``, the summary for ``print`` and Jupyter."""

from __future__ import annotations

import warnings

from .errors import ConditioningWarning

__all__ = ["OneLine", "Summarized", "accuracy_line", "inaccuracy", "warn_if_inaccurate"]


class OneLine:
    """Mixin: ``repr`` is ``Name(item, item, …)`` of the items ``_headline()`` returns.

    (Dataclasses using it pass ``repr=False``.)
    """

    __slots__ = ()

    def _headline(self) -> tuple[str, ...]:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(self._headline())})"


class Summarized(OneLine):
    """Mixin: a one-line ``repr`` (:class:`OneLine`); ``str`` and Jupyter give ``summary()``.

    Examples
    --------
    >>> class Box(Summarized):
    ...     def _headline(self):
    ...         return ("empty", "size=1")
    ...     def summary(self):
    ...         return "a box\\n  empty"
    >>> Box()
    Box(empty, size=1)
    >>> print(Box())
    a box
      empty
    """

    __slots__ = ()

    def summary(self) -> str:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def __str__(self) -> str:
        return self.summary()

    def _repr_pretty_(self, printer, cycle) -> None:  # IPython / Jupyter: the summary
        printer.text(repr(self) if cycle else self.summary())


def accuracy_line(cost: float, accuracy: float, floor: float) -> str:
    """The summary's accuracy line; a cost at or below the absolute ``floor`` (1e-12·ϱ(0, 0))
    is zero to working accuracy, and its accuracy is stated absolutely.

    Examples
    --------
    >>> accuracy_line(5.0, 2e-13, 1e-12)
    '  cost accuracy           2.0e-13 (relative, a-posteriori estimate)'
    >>> print(accuracy_line(3e-27, 1e-15, 1e-10).strip())
    cost accuracy           |error| <= 1.0e-25: zero to working accuracy (no transient ...)
    """
    if floor > 0 and abs(cost) <= floor:
        return (
            f"  cost accuracy           |error| <= {accuracy * floor:.1e}: zero to working "
            "accuracy (no transient to pay for)"
        )
    return f"  cost accuracy           {accuracy:.1e} (relative, a-posteriori estimate)"


def inaccuracy(cost: float, accuracy: float, floor: float) -> str:
    """What a ConditioningWarning says of a cost not known to its threshold: relative, or
    absolute for a cost at or below the ``floor`` (zero to working accuracy).

    Examples
    --------
    >>> inaccuracy(2.5, 3e-5, 1e-12)
    'the cost 2.5 is known only to a relative accuracy of 3.0e-05'
    """
    if floor > 0 and abs(cost) <= floor:
        return (
            f"γ* = {cost:.3g} is zero only to |error| ≤ {accuracy * floor:.2g} "
            f"({accuracy:.1e} of the floor)"
        )
    return f"the cost {cost:.10g} is known only to a relative accuracy of {accuracy:.1e}"


def warn_if_inaccurate(
    where: str, cost: float, accuracy: float, floor: float, *, above: float, see: str,
    stacklevel: int,
) -> None:  # fmt: skip
    """The ConditioningWarning of a cost not known to ``above`` (and only then: a cost that
    is zero to working accuracy, and known to be, is a correct answer). ``stacklevel`` as
    the caller would pass it to :func:`warnings.warn`."""
    if accuracy <= above:
        return
    warnings.warn(
        f"{where}: {inaccuracy(cost, accuracy, floor)} (> {above:.0e}); see {see}",
        ConditioningWarning,
        stacklevel=stacklevel + 1,
    )
