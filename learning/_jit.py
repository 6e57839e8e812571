"""``numba.njit`` typed for pyright: a compiled kernel is called like its Python source."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba as nb

F = TypeVar("F", bound=Callable[..., Any])


def njit(**options: Any) -> Callable[[F], F]:
    """``numba.njit(**options)`` whose result keeps the decorated function's signature."""
    return cast("Callable[[F], F]", nb.njit(**options))
