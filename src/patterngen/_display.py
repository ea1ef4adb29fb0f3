"""How results show themselves: one line for ``repr``, the summary for ``print`` and Jupyter."""

from __future__ import annotations

__all__ = ["Summarized"]


class Summarized:
    """Mixin: ``repr`` is one line of ``_headline()``; ``str`` and Jupyter give ``summary()``.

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

    def _headline(self) -> tuple[str, ...]:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def summary(self) -> str:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(self._headline())})"

    def __str__(self) -> str:
        return self.summary()

    def _repr_pretty_(self, printer, cycle) -> None:  # IPython / Jupyter: the summary
        printer.text(repr(self) if cycle else self.summary())
