"""How results show themselves: one line for ``repr``, the summary for ``print`` and Jupyter."""

from __future__ import annotations

__all__ = ["OneLine", "Summarized"]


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
