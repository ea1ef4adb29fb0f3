"""How results show themselves: one line for ``repr``, the summary for ``print`` and Jupyter."""

from __future__ import annotations

__all__ = ["Summarized"]


class Summarized:
    """Mixin: ``str(obj)`` and IPython/Jupyter display give ``obj.summary()``.

    Examples
    --------
    >>> class Box(Summarized):
    ...     def summary(self):
    ...         return "a box\\n  empty"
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
