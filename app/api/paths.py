"""Path parameters that leave a sibling route's word alone.

``/api/demos/{demo_id}`` would also match ``/api/demos/synthesize``, so a GET
there answered 422 ("demo_id: not an integer") instead of 405 with ``Allow:
POST``. :func:`id_segment` gives a convertor that matches any one path segment
except the named words: ``GET /api/demos/synthesize`` then finds only the POST
route (405 with ``Allow``), while ``GET /api/demos/abc`` still reaches the route
and gets the 422 that says ``demo_id`` is an integer. The OpenAPI path stays
``/api/demos/{demo_id}``.
"""

from __future__ import annotations

import re

from starlette.convertors import Convertor, register_url_convertor

__all__ = ["id_segment"]


class _Segment(Convertor[str]):
    """One path segment (the route validates the type); subclasses leave out words."""

    regex = "[^/]+"

    def convert(self, value: str) -> str:
        return value

    def to_string(self, value: str) -> str:
        return str(value)


def id_segment(param: str, *words: str) -> str:
    """``{param:CONVERTOR}``: the path parameter ``param``, matching any one segment
    but ``words`` alone (the sibling routes' literal segments)."""
    name = "segment_except_" + "_".join(words)
    alternatives = "|".join(re.escape(w) for w in words)
    regex = f"(?!(?:{alternatives})\\Z)[^/]+"
    register_url_convertor(name, type(name, (_Segment,), {"regex": regex})())
    return f"{{{param}:{name}}}"
